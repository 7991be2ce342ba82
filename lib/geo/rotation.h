// Angles and attitude: radians everywhere; degrees only through deg_to_rad/rad_to_deg at the edge.
//
// Attitude is the rotation R_world_body from the body frame (x forward, y starboard, z down) to the
// world NED frame, in the aerospace ZYX convention:
//   R_world_body = Rz(yaw) * Ry(pitch) * Rx(roll)
//   yaw   = heading: from north, clockwise seen from above (east = +pi/2)
//   pitch = nose up positive
//   roll  = starboard side down positive
// so a body vector is rotated first by roll about x, then pitch about y, then yaw about z.
#pragma once

#include <Eigen/Geometry>
#include <numbers>

namespace auvkit::geo {

constexpr double deg_to_rad(double deg) { return deg * (std::numbers::pi / 180.0); }
constexpr double rad_to_deg(double rad) { return rad * (180.0 / std::numbers::pi); }

// a wrapped into (-pi, pi].
double wrap_pi(double a_rad);
// a wrapped into [0, 2 pi): a heading for display.
double wrap_two_pi(double a_rad);
// The signed smallest rotation from b to a, in (-pi, pi]: angle_diff(0.1, 2 pi - 0.1) = 0.2.
inline double angle_diff(double a_rad, double b_rad) { return wrap_pi(a_rad - b_rad); }

struct RollPitchYaw {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
};

// q_world_body = Rz(yaw) Ry(pitch) Rx(roll).
Eigen::Quaterniond from_roll_pitch_yaw(double roll_rad, double pitch_rad, double yaw_rad);
inline Eigen::Quaterniond from_roll_pitch_yaw(const RollPitchYaw& a) {
  return from_roll_pitch_yaw(a.roll_rad, a.pitch_rad, a.yaw_rad);
}

// Inverse of from_roll_pitch_yaw: roll and yaw in (-pi, pi], pitch in [-pi/2, pi/2]. At gimbal lock
// (pitch = +-90 deg, where only yaw - roll or yaw + roll is defined) roll is set to 0 and the whole
// rotation about the vertical goes into yaw, so from_roll_pitch_yaw(result) still equals q.
// q need not be normalized.
RollPitchYaw roll_pitch_yaw(const Eigen::Quaterniond& q_world_body);

}  // namespace auvkit::geo
