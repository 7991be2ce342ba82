# Geodesy and frames: WGS84, ECEF, local NED, UTM/UPS, rotations, poses, sensor mountings.
# GeographicLib stays private: no public header includes it. Its Find module (FindGeographicLib.cmake)
# defines no imported target, only GeographicLib_LIBRARIES and GeographicLib_INCLUDE_DIRS.
auvkit_add_module(geo KIND LIGHT
  SOURCES
    geodetic.cpp
    mounting.cpp
    pose.cpp
    rotation.cpp
    utm.cpp
  DEPS Eigen3::Eigen auvkit::core
  PRIVATE_DEPS ${GeographicLib_LIBRARIES})
target_include_directories(auvkit_geo PRIVATE ${GeographicLib_INCLUDE_DIRS})

if(AUVKIT_BUILD_TESTS)
  # The tests measure errors with GeographicLib directly, independently of the code under test.
  auvkit_add_test(geo_tests
    SOURCES
      tests/geodetic_test.cpp
      tests/mounting_test.cpp
      tests/pose_test.cpp
      tests/rotation_test.cpp
      tests/utm_test.cpp
    DEPS auvkit::geo ${GeographicLib_LIBRARIES})
  target_include_directories(geo_tests PRIVATE ${GeographicLib_INCLUDE_DIRS})
endif()
