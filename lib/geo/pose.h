// Rigid transforms between frames, named by the frames they connect (STYLE.md section 9).
//
// A Pose3 value named T_a_b maps coordinates in frame b to frame a:
//   x_a = R_a_b x_b + p_a_b
// where p_a_b is the origin of b expressed in a (metres) and q is R_a_b as a unit quaternion. So
// T_world_body is the vehicle pose (body origin and attitude in world NED), and
//   T_a_c = T_a_b * T_b_c,   T_b_a = T_a_b.inverse(),   T_a_b = relative(T_w_a, T_w_b).
#pragma once

#include <Eigen/Geometry>

namespace auvkit::geo {

struct Pose3 {
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();  // R_a_b
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();          // p_a_b

  static Pose3 identity() { return {}; }
  static Pose3 from_isometry(const Eigen::Isometry3d& T);
  Eigen::Isometry3d isometry() const;

  // T_a_c = T_a_b * T_b_c:  q_a_c = q_a_b q_b_c,  p_a_c = p_a_b + R_a_b p_b_c.
  // The product is renormalized so that long chains do not drift off the unit sphere.
  Pose3 operator*(const Pose3& T_b_c) const;
  // x_a = R_a_b x_b + p_a_b for a point.
  Eigen::Vector3d operator*(const Eigen::Vector3d& x_b) const { return q * x_b + p_m; }
  // v_a = R_a_b v_b for a direction or velocity (no translation).
  Eigen::Vector3d rotate(const Eigen::Vector3d& v_b) const { return q * v_b; }
  // T_b_a:  q_b_a = q_a_b^-1,  p_b_a = -R_a_b^T p_a_b.
  Pose3 inverse() const;
};

// T_a_b = T_w_a^-1 T_w_b: b seen from a (odometry between two poses, sensor-to-sensor offsets).
inline Pose3 relative(const Pose3& T_w_a, const Pose3& T_w_b) { return T_w_a.inverse() * T_w_b; }

// Whether two poses agree within a translation (metres) and a rotation angle (radians).
bool is_approx(const Pose3& a, const Pose3& b, double tolerance_m, double tolerance_rad);

}  // namespace auvkit::geo
