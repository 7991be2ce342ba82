# EKF submap SLAM for side-scan landmarks (docs/slam/submaps.md): EKF-SLAM submaps bounded by feature count
# and uncertainty, a global level map of relations between submaps, loop candidates from it, Joint
# Compatibility Branch and Bound data association, and fusion of submaps that share enough landmarks.
# LIGHT: Eigen only (it can run onboard).
set(SUBMAP_SOURCES ekf_submap.cpp jcbb.cpp submap_slam.cpp)
if(SUBMAP_SOURCES)
  auvkit_add_module(submap KIND LIGHT
    SOURCES ${SUBMAP_SOURCES}
    DEPS Eigen3::Eigen auvkit::core auvkit::geo auvkit::posegraph)
endif()

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(submap_tests
    SOURCES tests/jcbb_test.cpp tests/smoother_test.cpp tests/submap_slam_test.cpp
    DEPS auvkit::submap)
endif()
