// Ceres is this file's only heavy dependency.
#include "vision/two_view_ba.h"

#include <ceres/ceres.h>

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace auvkit::vision {
namespace {

// Reprojection of X_1 in camera 1 (identity) and camera 2 (X_2 = R_21 X_1 + t_21), whitened.
struct TwoViewReprojection {
  TwoViewReprojection(const Eigen::Vector2d& x1, const Eigen::Vector2d& x2, double weight)
      : x1(x1), x2(x2), weight(weight) {}
  template <typename T>
  bool operator()(const T* q, const T* t, const T* X, T* r) const {
    const Eigen::Map<const Eigen::Quaternion<T>> q21(q);
    const Eigen::Map<const Eigen::Matrix<T, 3, 1>> t21(t), X1(X);
    const Eigen::Matrix<T, 3, 1> X2 = q21 * X1 + t21;
    r[0] = T(weight) * (X1[0] / X1[2] - T(x1[0]));
    r[1] = T(weight) * (X1[1] / X1[2] - T(x1[1]));
    r[2] = T(weight) * (X2[0] / X2[2] - T(x2[0]));
    r[3] = T(weight) * (X2[1] / X2[2] - T(x2[1]));
    return true;
  }
  Eigen::Vector2d x1, x2;
  double weight;
};

// Midpoint triangulation in camera 1: z1 x1 ~ R_12 z2 x2 + p_12.
std::optional<Eigen::Vector3d> triangulate(const Eigen::Vector2d& x1, const Eigen::Vector2d& x2,
                                           const geo::Pose3& T_c1_c2) {
  const Eigen::Vector3d a = x1.homogeneous(), b = T_c1_c2.rotate(x2.homogeneous());
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = a;
  A.col(1) = -b;
  const Eigen::Matrix2d AtA = A.transpose() * A;
  if (std::abs(AtA.determinant()) < 1e-12) return std::nullopt;  // parallel rays
  const Eigen::Vector2d z = AtA.ldlt().solve(A.transpose() * T_c1_c2.p_m);
  if (!(z[0] > 0.0 && z[1] > 0.0)) return std::nullopt;
  return 0.5 * (z[0] * a + (T_c1_c2.p_m + z[1] * b));
}

Eigen::Vector3d log_so3(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(s, q.w()) * q.vec() / s;
}

}  // namespace

std::optional<std::string> BundleAdjustmentOptions::check() const {
  std::ostringstream s;
  if (!(pixel_sigma_px > 0.0)) {
    s << "ba.pixel_sigma_px = " << pixel_sigma_px << ", must be > 0";
  } else if (!(huber_px > 0.0)) {
    s << "ba.huber_px = " << huber_px << ", must be > 0";
  } else if (max_iterations < 1) {
    s << "ba.max_iterations = " << max_iterations << ", must be >= 1";
  } else {
    return std::nullopt;
  }
  return s.str();
}

std::optional<TwoViewEstimate> refine_two_view(const std::vector<Eigen::Vector2d>& x1,
                                               const std::vector<Eigen::Vector2d>& x2,
                                               const geo::Pose3& T_c1_c2_initial, double focal_px,
                                               const BundleAdjustmentOptions& options) {
  if (auto problem = options.check()) throw core::UsageError("vision: " + *problem);
  if (x1.size() != x2.size()) throw core::UsageError("vision: refine_two_view: point lists differ in length");
  if (!(focal_px > 0.0)) throw core::UsageError("vision: refine_two_view: focal_px must be > 0");
  if (!(T_c1_c2_initial.p_m.norm() > 0.0)) return std::nullopt;
  geo::Pose3 T0 = T_c1_c2_initial;
  T0.p_m.normalize();

  TwoViewEstimate out;
  out.used.assign(x1.size(), false);
  std::vector<Eigen::Vector3d> points;
  std::vector<std::size_t> index;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (auto X = triangulate(x1[i], x2[i], T0)) {
      points.push_back(*X);
      index.push_back(i);
      out.used[i] = true;
    }
  }
  if (points.size() < 6) return std::nullopt;

  // Parameters in the form the residual uses: q_21 = q_12^-1, t_21 = -R_21 p_12 (unit, as |p_12| = 1).
  Eigen::Quaterniond q21 = T0.q.conjugate();
  Eigen::Vector3d t21 = -(q21 * T0.p_m);
  ceres::Problem problem;
  const double weight = focal_px / options.pixel_sigma_px;
  for (std::size_t k = 0; k < points.size(); ++k) {
    auto* cost = new ceres::AutoDiffCostFunction<TwoViewReprojection, 4, 4, 3, 3>(
        new TwoViewReprojection(x1[index[k]], x2[index[k]], weight));
    problem.AddResidualBlock(cost, new ceres::HuberLoss(options.huber_px / options.pixel_sigma_px),
                             q21.coeffs().data(), t21.data(), points[k].data());
  }
  problem.SetManifold(q21.coeffs().data(), new ceres::EigenQuaternionManifold);
  problem.SetManifold(t21.data(), new ceres::SphereManifold<3>);

  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ceres::SPARSE_SCHUR;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, &problem, &summary);
  if (!summary.IsSolutionUsable()) return std::nullopt;

  ceres::Covariance::Options cov_options;
  cov_options.algorithm_type = ceres::SPARSE_QR;
  ceres::Covariance covariance(cov_options);
  std::vector<std::pair<const double*, const double*>> blocks = {{q21.coeffs().data(), q21.coeffs().data()},
                                                                 {t21.data(), t21.data()},
                                                                 {q21.coeffs().data(), t21.data()}};
  if (!covariance.Compute(blocks, &problem)) return std::nullopt;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> qq;
  Eigen::Matrix<double, 2, 2, Eigen::RowMajor> tt;
  Eigen::Matrix<double, 3, 2, Eigen::RowMajor> qt;
  covariance.GetCovarianceBlockInTangentSpace(q21.coeffs().data(), q21.coeffs().data(), qq.data());
  covariance.GetCovarianceBlockInTangentSpace(t21.data(), t21.data(), tt.data());
  covariance.GetCovarianceBlockInTangentSpace(q21.coeffs().data(), t21.data(), qt.data());
  // Tangent covariance over xi = (q tangent 3, t tangent 2), in Ceres's manifold charts.
  Eigen::Matrix<double, 5, 5> C;
  C.topLeftCorner<3, 3>() = qq;
  C.bottomRightCorner<2, 2>() = tt;
  C.topRightCorner<3, 2>() = qt;
  C.bottomLeftCorner<2, 3>() = qt.transpose();

  // Output: u = p_12 = -R_21^T t_21, theta = log(q_12_hat^-1 q_12), by central differences through the
  // manifolds' Plus (the charts are smooth; this keeps us independent of their internal bases).
  const ceres::EigenQuaternionManifold qm;
  const ceres::SphereManifold<3> sm;
  const Eigen::Quaterniond q12_hat = q21.conjugate();
  const Eigen::Vector3d u_hat = -(q21.conjugate() * t21);
  auto output = [&](const Eigen::Matrix<double, 5, 1>& xi) {
    Eigen::Quaterniond q;
    Eigen::Vector3d t;
    qm.Plus(q21.coeffs().data(), xi.data(), q.coeffs().data());
    sm.Plus(t21.data(), xi.data() + 3, t.data());
    const Eigen::Quaterniond q12 = q.conjugate();
    Eigen::Matrix<double, 6, 1> y;
    y.head<3>() = -(q12 * t) - u_hat;
    y.tail<3>() = log_so3(q12_hat.conjugate() * q12);
    return y;
  };
  Eigen::Matrix<double, 6, 5> J;
  for (int k = 0; k < 5; ++k) {
    Eigen::Matrix<double, 5, 1> d = Eigen::Matrix<double, 5, 1>::Zero();
    d[k] = 1e-6;
    J.col(k) = (output(d) - output(-d)) / 2e-6;
  }
  out.covariance = J * C * J.transpose();

  const double m = 4.0 * static_cast<double>(points.size());
  const double n = 3.0 * static_cast<double>(points.size()) + 5.0;
  out.variance_factor = 2.0 * summary.final_cost / (m - n);
  if (options.scale_by_variance_factor && out.variance_factor > 1.0) out.covariance *= out.variance_factor;

  double sum_sq = 0.0;
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Eigen::Vector3d& X1 = points[k];
    const Eigen::Vector3d X2 = q21 * X1 + t21;
    sum_sq += ((X1.head<2>() / X1.z() - x1[index[k]]).squaredNorm() +
               (X2.head<2>() / X2.z() - x2[index[k]]).squaredNorm()) *
              focal_px * focal_px;
  }
  out.rms_px = std::sqrt(sum_sq / (2.0 * static_cast<double>(points.size())));
  out.points = points.size();
  out.T_c1_c2.q = q12_hat.normalized();
  out.T_c1_c2.p_m = u_hat.normalized();
  return out;
}

}  // namespace auvkit::vision
