# Camera registration for the pose graph (docs/slam/camera.md): the camera model and undistortion, CLAHE,
# SIFT, pose-constrained correspondence search, homography versus essential-matrix model selection and
# two-view bundle adjustment giving the 5-DOF camera constraint with its covariance.
# HEAVY (OpenCV features2d/calib3d, Ceres): one heavy dependency per .cpp, none in a public header.
set(VISION_SOURCES)
if(VISION_SOURCES)
  auvkit_add_module(vision KIND HEAVY
    SOURCES ${VISION_SOURCES}
    DEPS Eigen3::Eigen auvkit::core auvkit::geo auvkit::posegraph)
endif()

if(AUVKIT_BUILD_TESTS)
  # vision tests
endif()
