// Sonar models (forward-looking imaging, side-scan, profiling, single-beam depth, obstacle avoidance),
// formed by ray casting into the world: their scenario keys and models are documented in docs/sim/sonar.md.
#pragma once

#include <vector>

#include "sim/sensor.h"

namespace auvkit::sim {

std::vector<SensorType> sonar_sensor_types();

}  // namespace auvkit::sim
