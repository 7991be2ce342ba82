# Sonar models: forward-looking imaging, side-scan, profiling, single-beam depth and obstacle-avoidance
# sonars formed by ray casting through sim/raycast.h (docs/sim/sonar.md).
auvkit_add_module(sim_sonar KIND LIGHT
  SOURCES
    echo_model.cpp
    fls.cpp
    profiling.cpp
    sidescan.cpp
    sonar_sensors.cpp
  DEPS auvkit::sim auvkit::msg auvkit::proto)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_sonar_tests
    SOURCES
      tests/fls_test.cpp
      tests/profiling_test.cpp
      tests/sidescan_test.cpp
    DEPS auvkit::sim_sonar)
endif()
