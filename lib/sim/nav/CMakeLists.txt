auvkit_add_module(sim_nav KIND LIGHT
  SOURCES
    nav_sensors.cpp
  DEPS auvkit::sim auvkit::msg auvkit::proto)
