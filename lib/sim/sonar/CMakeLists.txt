auvkit_add_module(sim_sonar KIND LIGHT
  SOURCES
    sonar_sensors.cpp
  DEPS auvkit::sim auvkit::msg auvkit::proto)
