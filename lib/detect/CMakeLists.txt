# Detection in sonar images (docs/detect.md): the forward-looking sonar's polar two-level threshold with
# its data selection, the side-scan highlight/shadow detector, the boosted Haar cascade and its trainer,
# and the registration features. Light: C++, Eigen and OpenCV imgproc (its median filter) on float images
# (lib/detect/image.h), so auv-runner runs the same code onboard; no protobuf here (the stages in lib/tools
# adapt messages).
find_package(OpenCV REQUIRED COMPONENTS core imgproc)

# Each part lists its own sources.
set(DETECT_COMMON_SOURCES
  waterfall.cpp)
set(DETECT_FLS_SOURCES
  fls_detector.cpp
  fls_selection.cpp)
set(DETECT_SSS_SOURCES
  image_ops.cpp
  sonar_features.cpp
  sss_threshold.cpp)
set(DETECT_CASCADE_SOURCES
  cascade_train.cpp
  haar_cascade.cpp
  integral_image.cpp)

auvkit_add_module(detect KIND LIGHT
  SOURCES
    ${DETECT_COMMON_SOURCES}
    ${DETECT_FLS_SOURCES}
    ${DETECT_SSS_SOURCES}
    ${DETECT_CASCADE_SOURCES}
  DEPS Eigen3::Eigen auvkit::core
  PRIVATE_DEPS opencv_core opencv_imgproc)

if(AUVKIT_BUILD_TESTS)
  # One test binary per part (so each builds and runs alone).
  auvkit_add_test(detect_fls_tests
    SOURCES
      tests/fls_detector_test.cpp
      tests/fls_selection_test.cpp
    DEPS auvkit::detect)
  # Side-scan thresholding detector, registration features, image operations. The simulated-survey and
  # real-XTF tests read .auv logs and decode XTF, hence log/msg/decode; they run auv-sim.
  auvkit_add_test(detect_sss_tests
    SOURCES
      tests/image_ops_test.cpp
      tests/sonar_features_test.cpp
      tests/sss_threshold_test.cpp
    DEPS auvkit::detect auvkit::decode auvkit::log auvkit::msg auvkit::proto)
  add_dependencies(detect_sss_tests auv-sim)
  # Haar cascade and its trainer (synthetic images), and the shipped side-scan model on a held-out
  # auv-sim mission (reads it through lib/tools/cascade_training.h; runs auv-sim).
  auvkit_add_test(detect_cascade_tests
    SOURCES
      fuzz/fuzz_cascade_model.cpp
      tests/cascade_fuzz_test.cpp
      tests/cascade_train_test.cpp
      tests/haar_cascade_test.cpp
    DEPS auvkit::detect auvkit::tools auvkit::proto)
  add_dependencies(detect_cascade_tests auv-sim)
endif()
