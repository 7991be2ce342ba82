// PLACEHOLDER until the navigation sensor models land.
#include "sim/nav/nav_sensors.h"

namespace auvkit::sim {
std::vector<SensorType> nav_sensor_types() { return {}; }
}  // namespace auvkit::sim
