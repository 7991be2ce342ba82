# Helpers for tests only: where the shared data is, temporary directories, skipping when data is absent.
if(AUVKIT_BUILD_TESTS)
  add_library(auvkit_testing STATIC testing.cpp)
  add_library(auvkit::testing ALIAS auvkit_testing)
  target_include_directories(auvkit_testing PUBLIC ${PROJECT_SOURCE_DIR}/lib)
  target_link_libraries(auvkit_testing PUBLIC GTest::gtest)
  target_compile_definitions(auvkit_testing PRIVATE
    AUVKIT_SHARED_DATA_DEFAULT="${AUVKIT_SHARED_DATA_DIR}"
    AUVKIT_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}"
    AUVKIT_BUILD_DIR_DEFAULT="${PROJECT_BINARY_DIR}")
endif()

# A realistic synthetic .auv for tests and benchmarks (no GoogleTest dependency).
add_library(auvkit_sample_log STATIC sample_log.cpp)
add_library(auvkit::sample_log ALIAS auvkit_sample_log)
target_link_libraries(auvkit_sample_log PUBLIC auvkit::msg auvkit::log)
