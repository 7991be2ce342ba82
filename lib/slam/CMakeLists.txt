# Batch pose-graph optimisation on Ceres (docs/slam/solver.md): the factors of lib/posegraph as whitened
# residual blocks, rotation manifolds, robust losses, GNC for loop closures, marginal covariances.
# HEAVY (Ceres): only desktop tools (slam-batch) link it; no public header includes Ceres.
find_package(Ceres 2.1 REQUIRED)

set(SLAM_SOLVER_SOURCES solver.cpp)
set(SLAM_SOURCES ${SLAM_SOLVER_SOURCES})
auvkit_add_module(slam KIND HEAVY
  SOURCES ${SLAM_SOURCES}
  DEPS auvkit::posegraph auvkit::core
  PRIVATE_DEPS Ceres::ceres)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(slam_tests
    SOURCES tests/solver_test.cpp
    DEPS auvkit::slam)
  # The standard benchmarks from ../shared/data/posegraph against the published figures (skips without it).
  auvkit_add_test(slam_benchmark_graph_tests
    SOURCES tests/benchmark_graphs_test.cpp
    DEPS auvkit::slam auvkit::posegraph)
  # Wrong loop closures injected into real graphs, rejected by PCM and GNC, scored (docs/slam/outliers.md).
  auvkit_add_test(slam_outlier_tests
    SOURCES tests/loop_closure_outliers_test.cpp
    DEPS auvkit::slam auvkit::posegraph)
endif()
