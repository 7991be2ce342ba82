# Navigation sensor models (docs/sim/nav-sensors.md). They see the world only through sim/raycast.h.
auvkit_add_module(sim_nav KIND LIGHT
  SOURCES
    dvl.cpp
    error_model.cpp
    fixes.cpp
    inertial.cpp
    nav_sensors.cpp
    pressure.cpp
  DEPS auvkit::sim auvkit::msg auvkit::proto auvkit::geo)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_nav_tests
    SOURCES
      tests/nav_sensors_test.cpp
    DEPS auvkit::sim_nav)
endif()
