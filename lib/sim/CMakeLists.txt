# The mission simulator behind auv-sim: world, vehicle, sensors. Each part is its own module so that the
# sensor models build and test without Embree (they see the world only through sim/raycast.h), and the
# vehicle model without protobuf.
#
#   sim           random numbers, scenario config reading, the world's plain data, the sensor interface
#   sim_worldgen  seabed, objects and structures built from a scenario; PLY/OBJ/STL loading; the stern
#   sim_embree    HEAVY: the RayCaster over Embree
#   sim_vehicle   6-DOF dynamics, thrusters, adaptive control, guidance and mission plans
#   sim_nav       DVL, IMU/AHRS, depth, altimeter, GNSS, USBL/LBL models
#   sim_sonar     forward-looking, side-scan, profiling, single-beam and obstacle-avoidance sonars
#   sim_optical   the still camera
#   sim_sensors   the registry of every sensor type
auvkit_add_module(sim KIND LIGHT
  SOURCES
    config.cpp
    random.cpp
    world.cpp
  DEPS auvkit::eval auvkit::geo auvkit::core Eigen3::Eigen nlohmann_json::nlohmann_json)

add_subdirectory(worldgen)
add_subdirectory(embree)
add_subdirectory(vehicle)
add_subdirectory(nav)
add_subdirectory(sonar)
add_subdirectory(optical)

auvkit_add_module(sim_sensors KIND LIGHT
  SOURCES
    sensors.cpp
  DEPS auvkit::sim_nav auvkit::sim_optical auvkit::sim_sonar)

# The mission loop: scenario file in, .auv with every sensor and /truth/* out (HEAVY: it builds the Embree
# caster).
auvkit_add_module(sim_run KIND HEAVY
  SOURCES
    simulator.cpp
  DEPS auvkit::sim_sensors auvkit::sim_vehicle auvkit::sim_worldgen auvkit::sim_embree auvkit::decode auvkit::msg auvkit::log)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_tests
    SOURCES
      tests/config_test.cpp
      tests/random_test.cpp
      tests/world_test.cpp
    DEPS auvkit::sim)
endif()
