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
endif()
