# The pose graph (docs/slam/posegraph.md): variables and factors, graph files (g2o, TORO, iSAM), the
# information-matrix checks, the SE-Sync objective used as the accuracy yardstick, initialisation
# (chordal relaxation, spanning tree) and loop-closure consistency (PCM). LIGHT: Eigen only, so the onboard
# runner can keep a graph; the Ceres solver is lib/slam (HEAVY).
set(POSEGRAPH_CORE_SOURCES graph.cpp information.cpp)
set(POSEGRAPH_IO_SOURCES graph_io.cpp trajectory_io.cpp)
set(POSEGRAPH_INIT_SOURCES initialization.cpp objective.cpp)
set(POSEGRAPH_PCM_SOURCES max_clique.cpp outliers.cpp pcm.cpp)

set(POSEGRAPH_MISSION_SOURCES mission_graph.cpp)

set(POSEGRAPH_SOURCES ${POSEGRAPH_CORE_SOURCES} ${POSEGRAPH_IO_SOURCES} ${POSEGRAPH_INIT_SOURCES}
    ${POSEGRAPH_PCM_SOURCES} ${POSEGRAPH_MISSION_SOURCES})
auvkit_add_module(posegraph KIND LIGHT
  SOURCES ${POSEGRAPH_SOURCES}
  DEPS Eigen3::Eigen auvkit::core auvkit::geo)

if(AUVKIT_BUILD_TESTS)
  # core tests (lead)
  auvkit_add_test(posegraph_io_tests
    SOURCES fuzz/fuzz_graph_io.cpp tests/graph_io_fuzz_test.cpp tests/graph_io_test.cpp
      tests/trajectory_io_test.cpp
    DEPS auvkit::posegraph)
  auvkit_add_test(posegraph_init_tests
    SOURCES tests/initialization_test.cpp tests/objective_test.cpp
    DEPS auvkit::posegraph)
  auvkit_add_test(posegraph_pcm_tests
    SOURCES tests/max_clique_test.cpp tests/pcm_test.cpp
    DEPS auvkit::posegraph)
endif()

# The readers' libFuzzer target (scripts/fuzz.sh; the fuzz build has no tests).
if(AUVKIT_FUZZ)
  auvkit_add_fuzzer(fuzz_graph_io SOURCES fuzz/fuzz_graph_io.cpp DEPS auvkit::posegraph)
endif()
