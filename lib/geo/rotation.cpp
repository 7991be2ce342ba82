#include "geo/rotation.h"

#include <cmath>

namespace auvkit::geo {
namespace {

constexpr double kTwoPi = 2.0 * std::numbers::pi;

// Below this cos(pitch) (pitch within ~6e-8 deg of +-90 deg) roll and yaw are no longer separable from
// rounding noise in R, so roll is pinned to 0.
constexpr double kGimbalLockCosPitch = 1e-9;

}  // namespace

double wrap_pi(double a_rad) {
  // remainder() is exact and returns [-pi, pi]; fold -pi onto pi for a half-open range.
  const double r = std::remainder(a_rad, kTwoPi);
  return r <= -std::numbers::pi ? std::numbers::pi : r;
}

double wrap_two_pi(double a_rad) {
  double r = std::fmod(a_rad, kTwoPi);
  if (r < 0.0) r += kTwoPi;
  // -1e-20 + 2 pi rounds to 2 pi.
  return r >= kTwoPi ? 0.0 : r;
}

Eigen::Quaterniond from_roll_pitch_yaw(double roll_rad, double pitch_rad, double yaw_rad) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
                            Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
                            Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()));
}

RollPitchYaw roll_pitch_yaw(const Eigen::Quaterniond& q_world_body) {
  // With R = Rz(y) Ry(p) Rx(r) (c = cos, s = sin):
  //   R(0,0) = cy cp   R(1,0) = sy cp   R(2,0) = -sp   R(2,1) = cp sr   R(2,2) = cp cr
  //   pitch = atan2(-R(2,0), hypot(R(0,0), R(1,0))),  roll = atan2(R(2,1), R(2,2))
  // and, for any pitch once roll is known (M. Day, "Extracting Euler angles from a rotation matrix"):
  //   sin(yaw) = sr R(0,2) - cr R(0,1),  cos(yaw) = cr R(1,1) - sr R(1,2)
  // which stays consistent with roll even near gimbal lock.
  const Eigen::Matrix3d R = q_world_body.normalized().toRotationMatrix();
  const double cos_pitch = std::hypot(R(0, 0), R(1, 0));
  RollPitchYaw a;
  a.pitch_rad = std::atan2(-R(2, 0), cos_pitch);
  a.roll_rad = cos_pitch < kGimbalLockCosPitch ? 0.0 : wrap_pi(std::atan2(R(2, 1), R(2, 2)));
  const double sr = std::sin(a.roll_rad), cr = std::cos(a.roll_rad);
  // wrap_pi maps atan2's -pi (from a signed zero) onto pi.
  a.yaw_rad = wrap_pi(std::atan2(sr * R(0, 2) - cr * R(0, 1), cr * R(1, 1) - sr * R(1, 2)));
  return a;
}

}  // namespace auvkit::geo
