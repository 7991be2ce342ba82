// The residuals of every factor, as Ceres autodiff functors (private to lib/slam: includes Ceres).
//
// Each residual is whitened by the upper Cholesky factor U of its information matrix (U^T U = Omega), so
// that |U r|^2 = r^T Omega r also for full, non-diagonal matrices. (Ceres's own pose-graph examples use
// the lower factor L, which gives r^T L L^T r only when the matrix is diagonal.)
#pragma once

#include <ceres/autodiff_manifold.h>
#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <numbers>

#include "geo/pose.h"

namespace auvkit::slam::factors {

// a wrapped to [-pi, pi).
template <typename T>
T wrap_angle(const T& a) {
  using std::floor;
  const T two_pi(2.0 * std::numbers::pi);
  return a - two_pi * floor((a + T(std::numbers::pi)) / two_pi);
}

// Upper Cholesky factor; false when the matrix is not positive definite.
template <int N>
bool upper_factor(const Eigen::MatrixXd& information, Eigen::Matrix<double, N, N>& U) {
  const Eigen::Matrix<double, N, N> m = 0.5 * (information + information.transpose());
  const Eigen::LLT<Eigen::Matrix<double, N, N>> llt(m);
  if (llt.info() != Eigen::Success) return false;
  U = llt.matrixU();
  return U.allFinite();
}

// Orientation on the manifold with a right (body-frame) perturbation whose tangent is the rotation
// vector: Plus(q, d) = q Exp(d). The marginal covariances then come out in the tangent order of the
// information matrices (graph.h). Quaternions in Eigen's storage order (x, y, z, w).
struct RightQuaternionPlus {
  template <typename T>
  bool Plus(const T* x, const T* delta, T* x_plus_delta) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q(x);
    const T theta2 = delta[0] * delta[0] + delta[1] * delta[1] + delta[2] * delta[2];
    Eigen::Quaternion<T> dq;
    if (theta2 > T(1e-24)) {
      using std::cos;
      using std::sin;
      using std::sqrt;
      const T theta = sqrt(theta2);
      const T k = sin(theta / T(2)) / theta;
      dq = Eigen::Quaternion<T>(cos(theta / T(2)), k * delta[0], k * delta[1], k * delta[2]);
    } else {  // first order, exact derivative at 0
      dq = Eigen::Quaternion<T>(T(1), delta[0] / T(2), delta[1] / T(2), delta[2] / T(2));
    }
    Eigen::Map<Eigen::Quaternion<T>> out(x_plus_delta);
    out = (q * dq).normalized();
    return true;
  }
  template <typename T>
  bool Minus(const T* y, const T* x, T* y_minus_x) const {
    const Eigen::Map<const Eigen::Quaternion<T>> qy(y), qx(x);
    Eigen::Quaternion<T> dq = qx.conjugate() * qy;
    if (dq.w() < T(0)) dq.coeffs() = -dq.coeffs();
    const T s2 = dq.x() * dq.x() + dq.y() * dq.y() + dq.z() * dq.z();
    T k;
    if (s2 > T(1e-24)) {
      using std::atan2;
      using std::sqrt;
      const T s = sqrt(s2);
      k = T(2) * atan2(s, dq.w()) / s;
    } else {
      k = T(2);
    }
    y_minus_x[0] = k * dq.x();
    y_minus_x[1] = k * dq.y();
    y_minus_x[2] = k * dq.z();
    return true;
  }
};
using RightQuaternionManifold = ceres::AutoDiffManifold<RightQuaternionPlus, 4, 3>;

template <typename T>
using Vec3 = Eigen::Matrix<T, 3, 1>;

// Relative pose in 3-D: [R_a^T (p_b - p_a) - t_meas ; 2 vec(q_meas^-1 q_a^-1 q_b)].
struct RelativePose3 {
  RelativePose3(const geo::Pose3& T_a_b, const Eigen::Matrix<double, 6, 6>& U)
      : q_meas_inv(T_a_b.q.conjugate()), t_meas(T_a_b.p_m), U(U) {}
  template <typename T>
  bool operator()(const T* pa, const T* qa, const T* pb, const T* qb, T* r) const {
    const Eigen::Map<const Vec3<T>> p_a(pa), p_b(pb);
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(qa), q_b(qb);
    const Eigen::Quaternion<T> q_a_inv = q_a.conjugate();
    const Eigen::Quaternion<T> dq = q_meas_inv.cast<T>() * (q_a_inv * q_b);
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = q_a_inv * (p_b - p_a) - t_meas.cast<T>();
    e.template tail<3>() = T(2) * dq.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  Eigen::Quaterniond q_meas_inv;
  Eigen::Vector3d t_meas;
  Eigen::Matrix<double, 6, 6> U;
};

// Relative pose in 2-D: [R(th_a)^T (p_b - p_a) - t_meas ; wrap(th_b - th_a - th_meas)].
struct RelativePose2 {
  RelativePose2(double x, double y, double theta, const Eigen::Matrix3d& U)
      : x(x), y(y), theta(theta), U(U) {}
  template <typename T>
  bool operator()(const T* pa, const T* tha, const T* pb, const T* thb, T* r) const {
    using std::cos;
    using std::sin;
    const T c = cos(tha[0]), s = sin(tha[0]);
    const T dx = pb[0] - pa[0], dy = pb[1] - pa[1];
    Eigen::Matrix<T, 3, 1> e(c * dx + s * dy - T(x), -s * dx + c * dy - T(y),
                             wrap_angle(thb[0] - tha[0] - T(theta)));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  double x, y, theta;
  Eigen::Matrix3d U;
};

// Prior on a 3-D pose: the relative-pose error from the prior to the pose.
struct PosePrior3 {
  PosePrior3(const geo::Pose3& prior, const Eigen::Matrix<double, 6, 6>& U)
      : q_inv(prior.q.conjugate()), p(prior.p_m), U(U) {}
  template <typename T>
  bool operator()(const T* pp, const T* qq, T* r) const {
    const Eigen::Map<const Vec3<T>> p_x(pp);
    const Eigen::Map<const Eigen::Quaternion<T>> q_x(qq);
    const Eigen::Quaternion<T> dq = q_inv.cast<T>() * q_x;
    Eigen::Matrix<T, 6, 1> e;
    e.template head<3>() = q_inv.cast<T>() * (p_x - p.cast<T>());
    e.template tail<3>() = T(2) * dq.vec();
    Eigen::Map<Eigen::Matrix<T, 6, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  Eigen::Quaterniond q_inv;
  Eigen::Vector3d p;
  Eigen::Matrix<double, 6, 6> U;
};

struct PosePrior2 {
  PosePrior2(double x, double y, double theta, const Eigen::Matrix3d& U) : x(x), y(y), theta(theta), U(U) {}
  template <typename T>
  bool operator()(const T* pp, const T* th, T* r) const {
    using std::cos;
    using std::sin;
    const T c = T(std::cos(theta)), s = T(std::sin(theta));
    const T dx = pp[0] - T(x), dy = pp[1] - T(y);
    Eigen::Matrix<T, 3, 1> e(c * dx + s * dy, -s * dx + c * dy, wrap_angle(th[0] - T(theta)));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  double x, y, theta;
  Eigen::Matrix3d U;
};

// Depth of the body origin (world z, down positive).
struct Depth {
  Depth(double depth_m, double sigma_m) : depth(depth_m), inv_sigma(1.0 / sigma_m) {}
  template <typename T>
  bool operator()(const T* p, T* r) const {
    r[0] = (p[2] - T(depth)) * T(inv_sigma);
    return true;
  }
  double depth, inv_sigma;
};

// Roll and pitch (ZYX Euler) of the body.
struct RollPitch {
  RollPitch(double roll, double pitch, const Eigen::Matrix2d& U) : roll(roll), pitch(pitch), U(U) {}
  template <typename T>
  bool operator()(const T* qq, T* r) const {
    using std::asin;
    using std::atan2;
    const Eigen::Map<const Eigen::Quaternion<T>> q(qq);
    const Eigen::Matrix<T, 3, 3> R = q.toRotationMatrix();
    T sin_pitch = -R(2, 0);
    if (sin_pitch > T(1)) sin_pitch = T(1);
    if (sin_pitch < T(-1)) sin_pitch = T(-1);
    Eigen::Matrix<T, 2, 1> e(wrap_angle(atan2(R(2, 1), R(2, 2)) - T(roll)), asin(sin_pitch) - T(pitch));
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  double roll, pitch;
  Eigen::Matrix2d U;
};

// Absolute position (3 rows, or the horizontal 2).
template <int N>
struct Position {
  Position(const Eigen::Vector3d& p, const Eigen::Matrix<double, N, N>& U) : p(p), U(U) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    Eigen::Matrix<T, N, 1> e;
    for (int i = 0; i < N; ++i) e[i] = x[i] - T(p[i]);
    Eigen::Map<Eigen::Matrix<T, N, 1>> out(r);
    out = U.template cast<T>() * e;
    return true;
  }
  Eigen::Vector3d p;
  Eigen::Matrix<double, N, N> U;
};

// The heading (ZYX yaw) of a rotation.
template <typename Q>
typename Q::Scalar yaw(const Q& q) {
  using std::atan2;
  using T = typename Q::Scalar;
  const T x = q.x(), y = q.y(), z = q.z(), w = q.w();
  return atan2(T(2) * (w * z + x * y), T(1) - T(2) * (y * y + z * z));
}

// 3-DOF planar (sonar) constraint: x, y of b in a's levelled frame, and the heading change.
struct Planar {
  Planar(double dx, double dy, double dyaw, const Eigen::Matrix3d& U) : dx(dx), dy(dy), dyaw(dyaw), U(U) {}
  template <typename T>
  bool operator()(const T* pa, const T* qa, const T* pb, const T* qb, T* r) const {
    using std::cos;
    using std::sin;
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(qa), q_b(qb);
    const T ya = yaw(q_a);
    const T c = cos(ya), s = sin(ya);
    const T ddx = pb[0] - pa[0], ddy = pb[1] - pa[1];
    Eigen::Matrix<T, 3, 1> e(c * ddx + s * ddy - T(dx), -s * ddx + c * ddy - T(dy),
                             wrap_angle(yaw(q_b) - ya - T(dyaw)));
    Eigen::Map<Eigen::Matrix<T, 3, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  double dx, dy, dyaw;
  Eigen::Matrix3d U;
};

// 5-DOF camera constraint: baseline azimuth and elevation in a's body frame, and the relative rotation.
struct Camera {
  Camera(double azimuth, double elevation, const Eigen::Quaterniond& q_a_b,
         const Eigen::Matrix<double, 5, 5>& U)
      : azimuth(azimuth), elevation(elevation), q_meas_inv(q_a_b.conjugate()), U(U) {}
  template <typename T>
  bool operator()(const T* pa, const T* qa, const T* pb, const T* qb, T* r) const {
    using std::atan2;
    using std::sqrt;
    const Eigen::Map<const Vec3<T>> p_a(pa), p_b(pb);
    const Eigen::Map<const Eigen::Quaternion<T>> q_a(qa), q_b(qb);
    const Eigen::Quaternion<T> q_a_inv = q_a.conjugate();
    const Vec3<T> t = q_a_inv * (p_b - p_a);
    // The tiny offset keeps the derivative finite when the two poses coincide.
    const T horizontal = sqrt(t[0] * t[0] + t[1] * t[1] + T(1e-18));
    const Eigen::Quaternion<T> dq = q_meas_inv.cast<T>() * (q_a_inv * q_b);
    Eigen::Matrix<T, 5, 1> e;
    e[0] = wrap_angle(atan2(t[1], t[0]) - T(azimuth));
    e[1] = atan2(-t[2], horizontal) - T(elevation);
    e.template tail<3>() = T(2) * dq.vec();
    Eigen::Map<Eigen::Matrix<T, 5, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  double azimuth, elevation;
  Eigen::Quaterniond q_meas_inv;
  Eigen::Matrix<double, 5, 5> U;
};

// A landmark seen from a 3-D pose: R^T (l - p) - z.
struct Landmark3 {
  Landmark3(const Eigen::Vector3d& z, const Eigen::Matrix3d& U) : z(z), U(U) {}
  template <typename T>
  bool operator()(const T* pp, const T* qq, const T* ll, T* r) const {
    const Eigen::Map<const Vec3<T>> p(pp), l(ll);
    const Eigen::Map<const Eigen::Quaternion<T>> q(qq);
    const Vec3<T> e = q.conjugate() * (l - p) - z.cast<T>();
    Eigen::Map<Vec3<T>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  Eigen::Vector3d z;
  Eigen::Matrix3d U;
};

// A landmark seen from a 2-D pose.
struct Landmark2 {
  Landmark2(const Eigen::Vector2d& z, const Eigen::Matrix2d& U) : z(z), U(U) {}
  template <typename T>
  bool operator()(const T* pp, const T* th, const T* ll, T* r) const {
    using std::cos;
    using std::sin;
    const T c = cos(th[0]), s = sin(th[0]);
    const T dx = ll[0] - pp[0], dy = ll[1] - pp[1];
    Eigen::Matrix<T, 2, 1> e(c * dx + s * dy - T(z[0]), -s * dx + c * dy - T(z[1]));
    Eigen::Map<Eigen::Matrix<T, 2, 1>> out(r);
    out = U.cast<T>() * e;
    return true;
  }
  Eigen::Vector2d z;
  Eigen::Matrix2d U;
};

}  // namespace auvkit::slam::factors
