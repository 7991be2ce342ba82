# Front ends that turn sonar data into pose-graph constraints (docs/slam/frontends.md): NDT registration of
# sonar feature points on the local plane (3-DOF planar constraints), link proposals from the predicted
# footprint overlap of two views (sonar fans, camera footprints), keyframe selection by distance travelled and
# feature richness. LIGHT: Eigen only, so the onboard runner can propose and register links.
set(FRONTEND_NDT_SOURCES ndt.cpp sonar_points.cpp)
set(FRONTEND_CANDIDATES_SOURCES candidates.cpp keyframes.cpp)

set(FRONTEND_SOURCES ${FRONTEND_NDT_SOURCES} ${FRONTEND_CANDIDATES_SOURCES})
if(FRONTEND_SOURCES)
  auvkit_add_module(frontend KIND LIGHT
    SOURCES ${FRONTEND_SOURCES}
    DEPS Eigen3::Eigen auvkit::core auvkit::detect auvkit::geo auvkit::posegraph)
endif()

if(AUVKIT_BUILD_TESTS)
  # ndt tests
  auvkit_add_test(frontend_ndt_tests
    SOURCES tests/ndt_test.cpp tests/sonar_points_test.cpp
    DEPS auvkit::frontend)
  # candidates tests
  auvkit_add_test(frontend_candidates_tests
    SOURCES tests/candidates_test.cpp tests/keyframes_test.cpp
    DEPS auvkit::frontend)
endif()
