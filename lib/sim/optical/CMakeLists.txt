# Optical sensors: a still camera (pinhole + plumb_bob distortion) rendered by casting one ray per pixel
# through sim/raycast.h, lit by a lamp at the camera (docs/sim/camera.md).
auvkit_add_module(sim_optical KIND LIGHT
  SOURCES
    camera.cpp
  DEPS auvkit::sim auvkit::msg auvkit::proto)

if(AUVKIT_BUILD_TESTS)
  auvkit_add_test(sim_optical_tests
    SOURCES
      tests/camera_test.cpp
    DEPS auvkit::sim_optical)
endif()
