# Helpers for tests only: where the shared data is, temporary directories, skipping when data is absent.
add_library(auvkit_testing STATIC testing.cpp)
add_library(auvkit::testing ALIAS auvkit_testing)
target_include_directories(auvkit_testing PUBLIC ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(auvkit_testing PUBLIC GTest::gtest)
target_compile_definitions(auvkit_testing PRIVATE
  AUVKIT_SHARED_DATA_DEFAULT="${AUVKIT_SHARED_DATA_DIR}"
  AUVKIT_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}"
  AUVKIT_BUILD_DIR_DEFAULT="${PROJECT_BINARY_DIR}")
