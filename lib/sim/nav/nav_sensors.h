// Navigation sensor models (DVL, IMU/AHRS, pressure depth, altimeter, GNSS, USBL/LBL): their scenario
// keys and error models are documented in docs/sim/nav-sensors.md.
#pragma once

#include <vector>

#include "sim/sensor.h"

namespace auvkit::sim {

std::vector<SensorType> nav_sensor_types();

}  // namespace auvkit::sim
