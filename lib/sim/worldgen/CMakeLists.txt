# The world built from a scenario: seabed, objects, structures (docs/sim/world.md).
auvkit_add_module(sim_worldgen KIND LIGHT
  SOURCES
    geotiff.cpp
    seabed.cpp
    shapes.cpp
    worldgen.cpp
  DEPS auvkit::sim)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_worldgen_tests
    SOURCES
      tests/worldgen_test.cpp
    DEPS auvkit::sim_worldgen)
endif()
