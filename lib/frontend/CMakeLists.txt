# Front ends that turn sonar data into pose-graph constraints (docs/slam/frontends.md): NDT registration of
# sonar feature points on the local plane (3-DOF planar constraints), link proposals from the predicted
# footprint overlap of two views (sonar fans, camera footprints), keyframe selection by distance travelled and
# feature richness. LIGHT: Eigen only, so the onboard runner can propose and register links.
set(FRONTEND_NDT_SOURCES)
set(FRONTEND_CANDIDATES_SOURCES)

set(FRONTEND_SOURCES ${FRONTEND_NDT_SOURCES} ${FRONTEND_CANDIDATES_SOURCES})
if(FRONTEND_SOURCES)
  auvkit_add_module(frontend KIND LIGHT
    SOURCES ${FRONTEND_SOURCES}
    DEPS Eigen3::Eigen auvkit::core auvkit::geo auvkit::posegraph)
endif()

if(AUVKIT_BUILD_TESTS)
  # ndt tests
  # candidates tests
endif()
