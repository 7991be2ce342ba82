#include "geo/mounting.h"

#include <cmath>

#include "geo/internal.h"

namespace auvkit::geo {

std::optional<std::string> SensorMounting::check() const {
  if (sensor.empty()) return std::string("sensor mounting has no sensor name");
  if (!lever_arm_body_m.allFinite()) return sensor + ": lever_arm_body_m is not finite";
  if (!q_body_sensor.coeffs().allFinite()) return sensor + ": q_body_sensor is not finite";
  // A quaternion read from metadata with 6-7 digits is unit to about 1e-7.
  const double norm = q_body_sensor.norm();
  if (!(std::abs(norm - 1.0) <= 1e-6)) {
    return sensor + ": q_body_sensor has norm " + internal::format_number(norm) + ", must be 1 (+-1e-6)";
  }
  return std::nullopt;
}

Eigen::Quaterniond q_fsd_optical() {
  Eigen::Matrix3d R_fsd_optical;
  R_fsd_optical << 0, 0, 1,  //
      1, 0, 0,               //
      0, 1, 0;
  return Eigen::Quaterniond(R_fsd_optical);
}

}  // namespace auvkit::geo
