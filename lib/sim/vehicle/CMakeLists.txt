# 6-DOF AUV dynamics, thrusters and allocation, guidance, adaptive control and mission plans (no protobuf).
auvkit_add_module(sim_vehicle KIND LIGHT
  SOURCES
    control.cpp
    mission.cpp
    tracking_trial.cpp
    vehicle_model.cpp
    vehicle_sim.cpp
  DEPS auvkit::sim Eigen3::Eigen)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_vehicle_tests
    SOURCES
      tests/control_test.cpp
      tests/mission_test.cpp
      tests/vehicle_test.cpp
    DEPS auvkit::sim_vehicle)
endif()

if(AUVKIT_BUILD_TESTS)
  # Writes docs/img/controller-robustness.svg: build-*/lib/sim/vehicle/tracking_plot docs/img/controller-robustness.svg
  add_executable(tracking_plot tools/tracking_plot.cpp)
  target_link_libraries(tracking_plot PRIVATE auvkit::sim_vehicle)
  target_compile_options(tracking_plot PRIVATE -Wall -Wextra)
endif()
