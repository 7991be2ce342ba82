#include "geo/pose.h"

namespace auvkit::geo {

Pose3 Pose3::from_isometry(const Eigen::Isometry3d& T) {
  return {Eigen::Quaterniond(T.rotation()).normalized(), T.translation()};
}

Eigen::Isometry3d Pose3::isometry() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = p_m;
  return T;
}

Pose3 Pose3::operator*(const Pose3& T_b_c) const { return {(q * T_b_c.q).normalized(), p_m + q * T_b_c.p_m}; }

Pose3 Pose3::inverse() const {
  const Eigen::Quaterniond q_inv = q.conjugate();
  return {q_inv, -(q_inv * p_m)};
}

bool is_approx(const Pose3& a, const Pose3& b, double tolerance_m, double tolerance_rad) {
  return (a.p_m - b.p_m).norm() <= tolerance_m && a.q.angularDistance(b.q) <= tolerance_rad;
}

}  // namespace auvkit::geo
