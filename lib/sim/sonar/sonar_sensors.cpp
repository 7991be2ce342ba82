// PLACEHOLDER until the sonar models land.
#include "sim/sonar/sonar_sensors.h"

namespace auvkit::sim {
std::vector<SensorType> sonar_sensor_types() { return {}; }
}  // namespace auvkit::sim
