# The RayCaster over Embree 3 (HEAVY: Embree stays out of the light modules and of every public header).
find_package(embree 3 REQUIRED)

auvkit_add_module(sim_embree KIND HEAVY
  SOURCES
    embree_caster.cpp
  DEPS auvkit::sim
  PRIVATE_DEPS embree)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_embree_tests
    SOURCES
      tests/embree_caster_test.cpp
    DEPS auvkit::sim_embree auvkit::sim_worldgen)
endif()
