cmake_minimum_required(VERSION 3.25)
# C is enabled because PCL's CMake config pulls VTK, which needs it.
project(auvkit VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

find_program(AUVKIT_CCACHE ccache)
if(AUVKIT_CCACHE)
  set(CMAKE_C_COMPILER_LAUNCHER ${AUVKIT_CCACHE})
  set(CMAKE_CXX_COMPILER_LAUNCHER ${AUVKIT_CCACHE})
endif()

option(AUVKIT_BUILD_TESTS "Build the tests" ON)
option(AUVKIT_BUILD_BENCH "Build the benchmarks" ON)

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake /usr/share/cmake/geographiclib)
include(AuvkitModules)

# Light dependencies: everything auv-runner may link.
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GeographicLib REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)

if(AUVKIT_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# Shared test data lives beside the checkout (../shared/data); AUVKIT_SHARED_DATA overrides at run time.
get_filename_component(AUVKIT_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)

add_subdirectory(proto)
add_subdirectory(lib)
add_subdirectory(apps)
if(AUVKIT_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(AUVKIT_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
