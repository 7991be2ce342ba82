# Camera registration for the pose graph (docs/slam/camera.md): the camera model and undistortion, CLAHE,
# SIFT, pose-constrained correspondence search, homography versus essential-matrix model selection and
# two-view bundle adjustment giving the 5-DOF camera constraint with its covariance.
# HEAVY (OpenCV features2d/calib3d, Ceres): one heavy dependency per .cpp, none in a public header.
find_package(OpenCV REQUIRED COMPONENTS core imgproc features2d calib3d)
find_package(Ceres 2.1 REQUIRED)

set(VISION_SOURCES
  camera_model.cpp
  features.cpp
  registration.cpp
  two_view.cpp
  two_view_ba.cpp)
auvkit_add_module(vision KIND HEAVY
  SOURCES ${VISION_SOURCES}
  DEPS Eigen3::Eigen auvkit::core auvkit::geo auvkit::posegraph
  PRIVATE_DEPS opencv_core opencv_imgproc opencv_features2d opencv_calib3d Ceres::ceres)

# The rendered textured plane the registration tests and bench/vision_bench.cpp measure on.
if(AUVKIT_BUILD_TESTS OR AUVKIT_BUILD_BENCH)
  add_library(auvkit_vision_rendered_plane STATIC tests/rendered_plane.cpp)
  target_include_directories(auvkit_vision_rendered_plane PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  target_link_libraries(auvkit_vision_rendered_plane PUBLIC auvkit::vision auvkit::geo opencv_core
                                                            PRIVATE opencv_calib3d)
  target_compile_options(auvkit_vision_rendered_plane PRIVATE -Wall -Wextra)
endif()

if(AUVKIT_BUILD_TESTS)
  # Synthetic geometry: camera model against OpenCV, GRIC model selection, bundle adjustment covariance.
  auvkit_add_test(vision_geometry_tests
    SOURCES tests/geometry_test.cpp
    DEPS auvkit::vision opencv_core opencv_calib3d)
  # The pipeline on rendered views of a textured plane (OpenCV renders them, independently of the code).
  auvkit_add_test(vision_registration_tests
    SOURCES tests/registration_test.cpp
    DEPS auvkit::vision auvkit::geo auvkit_vision_rendered_plane opencv_core opencv_calib3d)
endif()
