#include "sim/nav/nav_sensors.h"
#include "sim/optical/camera.h"
#include "sim/sensor.h"
#include "sim/sonar/sonar_sensors.h"

namespace auvkit::sim {

const std::vector<SensorType>& sensor_types() {
  static const std::vector<SensorType> types = [] {
    std::vector<SensorType> all = nav_sensor_types();
    for (auto& t : sonar_sensor_types()) all.push_back(std::move(t));
    for (auto& t : optical::optical_sensor_types()) all.push_back(std::move(t));
    return all;
  }();
  return types;
}

}  // namespace auvkit::sim
