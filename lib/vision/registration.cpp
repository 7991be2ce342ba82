// The registration pipeline. No heavy dependency of its own: it calls features.cpp and two_view.cpp
// (OpenCV) and two_view_ba.cpp (Ceres).
#include "vision/registration.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <functional>
#include <numbers>
#include <sstream>

#include "core/error.h"

namespace auvkit::vision {
namespace {

using Vector5d = Eigen::Matrix<double, 5, 1>;
using Matrix5d = Eigen::Matrix<double, 5, 5>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

Eigen::Quaterniond exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Quaterniond(1, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, w / a));
}

Eigen::Vector3d log_so3(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0) q.coeffs() = -q.coeffs();
  const double s = q.vec().norm();
  if (s < 1e-12) return 2.0 * q.vec();
  return 2.0 * std::atan2(s, q.w()) * q.vec() / s;
}

double wrap_pi(double a) {
  a = std::remainder(a, 2.0 * std::numbers::pi);
  return a;
}

// (azimuth, elevation, rotation) of b relative to a, in the factor's residual convention.
Vector5d five_dof_difference(const FiveDof& a, const FiveDof& b) {
  Vector5d d;
  d[0] = wrap_pi(b.azimuth_rad - a.azimuth_rad);
  d[1] = b.elevation_rad - a.elevation_rad;
  d.tail<3>() = log_so3(a.q_from_to.conjugate() * b.q_from_to);
  return d;
}

// Central-difference Jacobian of f: R^N -> R^M at 0.
template <int M, int N>
Eigen::Matrix<double, M, N> numeric_jacobian(
    const std::function<Eigen::Matrix<double, M, 1>(const Eigen::Matrix<double, N, 1>&)>& f, double h) {
  Eigen::Matrix<double, M, N> J;
  for (int k = 0; k < N; ++k) {
    Eigen::Matrix<double, N, 1> d = Eigen::Matrix<double, N, 1>::Zero();
    d[k] = h;
    J.col(k) = (f(d) - f(-d)) / (2.0 * h);
  }
  return J;
}

// A relative pose perturbed in the (dp, dtheta) convention of RelativePosePrior.
geo::Pose3 perturbed(const geo::Pose3& T, const Vector6d& d) {
  return {(T.q * exp_so3(d.tail<3>())).normalized(), T.p_m + d.head<3>()};
}

struct Context {
  const PinholeCamera& camera;
  const RegistrationOptions& options;
  const Features& from;
  const Features& to;
  const std::vector<Eigen::Vector2d>& x_from;
  const std::vector<Eigen::Vector2d>& x_to;
  geo::Pose3 T_body_camera;
  geo::Pose3 T_c1_c2_prior;
  Matrix6d covariance_c1;  // of T_c1_c2_prior, (dp, dtheta) in camera 1
  double baseline_m;       // |p_c1_c2| of the prior: the scale of the lever-arm correction
  FiveDof prior_five;
  Matrix5d prior_five_covariance;
};

RegistrationResult attempt(const Context& c, const std::vector<Match>& matches, bool constrained) {
  RegistrationResult r;
  r.prior_matching_used = constrained;
  r.features_from = c.from.size();
  r.features_to = c.to.size();
  r.putative_matches = matches.size();
  const RegistrationOptions& o = c.options;
  auto reject = [&](RegistrationStatus status, const std::string& why) {
    r.status = status;
    r.reason = why;
    return r;
  };
  const std::size_t needed = static_cast<std::size_t>(std::max(o.min_inliers, o.model.min_correspondences));
  if (matches.size() < needed) {
    return reject(RegistrationStatus::kTooFewMatches,
                  "too few matches: " + std::to_string(matches.size()) + " < " + std::to_string(needed));
  }
  std::vector<Eigen::Vector2d> x1, x2;
  for (const Match& m : matches) {
    x1.push_back(c.x_from[static_cast<std::size_t>(m.from)]);
    x2.push_back(c.x_to[static_cast<std::size_t>(m.to)]);
  }
  const double f = c.camera.focal_px();
  const ModelSelection sel = select_model(x1, x2, f, o.model, c.T_c1_c2_prior);
  r.model = sel.model;
  r.gric_homography = sel.gric_homography;
  r.gric_essential = sel.gric_essential;
  r.inliers = sel.inlier_count;
  if (sel.model == TwoViewModel::kNone || !sel.T_c1_c2) {
    return reject(RegistrationStatus::kTooFewInliers, "no homography or essential matrix with a valid pose");
  }
  if (sel.inlier_count < static_cast<std::size_t>(o.min_inliers)) {
    return reject(RegistrationStatus::kTooFewInliers, std::string("too few ") + to_string(sel.model) +
                                                          " inliers: " + std::to_string(sel.inlier_count) +
                                                          " < " + std::to_string(o.min_inliers));
  }
  std::vector<Eigen::Vector2d> y1, y2;
  for (std::size_t i = 0; i < x1.size(); ++i) {
    if (sel.inliers[i]) {
      y1.push_back(x1[i]);
      y2.push_back(x2[i]);
    }
  }
  const auto est = refine_two_view(y1, y2, *sel.T_c1_c2, f, o.bundle_adjustment);
  if (!est) {
    return reject(
        RegistrationStatus::kBundleAdjustmentFailed,
        "bundle adjustment failed (too few points in front of both cameras or a singular covariance)");
  }
  r.camera_estimate = est;
  r.inliers = est->points;
  r.rms_px = est->rms_px;
  if (est->points < static_cast<std::size_t>(o.min_inliers)) {
    return reject(RegistrationStatus::kTooFewInliers,
                  "too few triangulated inliers: " + std::to_string(est->points) + " < " +
                      std::to_string(o.min_inliers));
  }
  const double ratio = static_cast<double>(est->points) / static_cast<double>(matches.size());
  if (ratio < o.min_inlier_ratio) {
    std::ostringstream s;
    s << "inlier ratio " << ratio << " < " << o.min_inlier_ratio;
    return reject(RegistrationStatus::kLowInlierRatio, s.str());
  }
  if (est->rms_px > o.max_rms_px) {
    std::ostringstream s;
    s << "reprojection error " << est->rms_px << " px > " << o.max_rms_px << " px";
    return reject(RegistrationStatus::kHighReprojectionError, s.str());
  }

  // Camera estimate -> body 5-DOF. Minimal camera parameters: alpha (2) in an orthonormal basis B of the
  // direction's tangent plane, theta (3) the right perturbation of q_c1_c2, and ds the error of the baseline
  // length taken from the prior (it matters only with a lever arm; its variance u^T Sigma_pp u comes from
  // the prior's camera-frame covariance and is independent of the image measurement).
  const Eigen::Vector3d u = est->T_c1_c2.p_m;
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = u.unitOrthogonal();
  B.col(1) = u.cross(B.col(0));
  Matrix6d C_min = Matrix6d::Zero();
  C_min.topLeftCorner<2, 2>() = B.transpose() * est->covariance.topLeftCorner<3, 3>() * B;
  C_min.block<2, 3>(0, 2) = B.transpose() * est->covariance.topRightCorner<3, 3>();
  C_min.block<3, 2>(2, 0) = C_min.block<2, 3>(0, 2).transpose();
  C_min.block<3, 3>(2, 2) = est->covariance.bottomRightCorner<3, 3>();
  const Eigen::Vector3d u_prior = c.T_c1_c2_prior.p_m.normalized();
  C_min(5, 5) = u_prior.dot(c.covariance_c1.topLeftCorner<3, 3>() * u_prior);
  auto body_of = [&](const Vector6d& d) {
    geo::Pose3 T_c;
    T_c.q = (est->T_c1_c2.q * exp_so3(d.segment<3>(2))).normalized();
    T_c.p_m = (c.baseline_m + d[5]) * (u + B * d.head<2>()).normalized();
    return five_dof_of(c.T_body_camera * T_c * c.T_body_camera.inverse());
  };
  const FiveDof measured = body_of(Vector6d::Zero());
  const Eigen::Matrix<double, 5, 6> J = numeric_jacobian<5, 6>(
      [&](const Vector6d& d) { return five_dof_difference(measured, body_of(d)); }, 1e-7);
  r.covariance = J * C_min * J.transpose();
  r.covariance = 0.5 * (r.covariance + r.covariance.transpose()).eval();
  const Eigen::LLT<Matrix5d> llt(r.covariance);
  if (llt.info() != Eigen::Success) {
    return reject(RegistrationStatus::kBundleAdjustmentFailed,
                  "constraint covariance is not positive definite");
  }

  const Vector5d diff = five_dof_difference(c.prior_five, measured);
  const Matrix5d S = r.covariance + c.prior_five_covariance;
  r.prior_chi2 = diff.dot(S.ldlt().solve(diff));
  if (o.max_prior_chi2 > 0.0 && !(r.prior_chi2 <= o.max_prior_chi2)) {
    std::ostringstream s;
    s << "inconsistent with the navigation prior: chi2 " << r.prior_chi2 << " > " << o.max_prior_chi2;
    return reject(RegistrationStatus::kInconsistentWithPrior, s.str());
  }

  posegraph::CameraFactor factor;
  factor.azimuth_rad = measured.azimuth_rad;
  factor.elevation_rad = measured.elevation_rad;
  factor.q_from_to = measured.q_from_to;
  factor.information = llt.solve(Matrix5d::Identity());
  factor.information = 0.5 * (factor.information + factor.information.transpose()).eval();
  factor.kind = posegraph::EdgeKind::kLoopClosure;
  factor.source.file = "camera";
  r.factor = factor;
  r.status = RegistrationStatus::kAccepted;
  return r;
}

}  // namespace

std::optional<std::string> RegistrationOptions::check() const {
  if (auto p = features.check()) return p;
  if (auto p = matching.check()) return p;
  if (auto p = model.check()) return p;
  if (auto p = bundle_adjustment.check()) return p;
  std::ostringstream s;
  if (!use_prior_matching && !fallback_unconstrained) {
    s << "registration.use_prior_matching and fallback_unconstrained are both false: no matching to run";
  } else if (min_features < 8) {
    s << "registration.min_features = " << min_features << ", must be >= 8";
  } else if (min_inliers < 6) {
    s << "registration.min_inliers = " << min_inliers << ", must be >= 6";
  } else if (!(min_inlier_ratio >= 0.0 && min_inlier_ratio <= 1.0)) {
    s << "registration.min_inlier_ratio = " << min_inlier_ratio << ", must be in [0, 1]";
  } else if (!(max_rms_px > 0.0)) {
    s << "registration.max_rms_px = " << max_rms_px << ", must be > 0";
  } else if (!(max_prior_chi2 >= 0.0)) {
    s << "registration.max_prior_chi2 = " << max_prior_chi2 << ", must be >= 0 (0 disables)";
  } else {
    return std::nullopt;
  }
  return s.str();
}

const char* to_string(RegistrationStatus status) {
  switch (status) {
    case RegistrationStatus::kAccepted:
      return "accepted";
    case RegistrationStatus::kTooFewFeatures:
      return "too_few_features";
    case RegistrationStatus::kNoBaseline:
      return "no_baseline";
    case RegistrationStatus::kTooFewMatches:
      return "too_few_matches";
    case RegistrationStatus::kTooFewInliers:
      return "too_few_inliers";
    case RegistrationStatus::kLowInlierRatio:
      return "low_inlier_ratio";
    case RegistrationStatus::kBundleAdjustmentFailed:
      return "bundle_adjustment_failed";
    case RegistrationStatus::kHighReprojectionError:
      return "high_reprojection_error";
    case RegistrationStatus::kInconsistentWithPrior:
      return "inconsistent_with_prior";
  }
  return "unknown";
}

FiveDof five_dof_of(const geo::Pose3& T) {
  FiveDof f;
  const Eigen::Vector3d& t = T.p_m;
  f.azimuth_rad = std::atan2(t.y(), t.x());
  f.elevation_rad = std::atan2(-t.z(), std::hypot(t.x(), t.y()));
  f.q_from_to = T.q.normalized();
  return f;
}

RegistrationResult register_views(const GreyImageView& image_from, const GreyImageView& image_to,
                                  const PinholeCamera& camera, const geo::SensorMounting& mounting,
                                  const RelativePosePrior& prior, const RegistrationOptions& options) {
  if (auto p = options.check()) throw core::UsageError("vision: " + *p);
  return register_features(extract_features(image_from, options.features),
                           extract_features(image_to, options.features), camera, mounting, prior, options);
}

RegistrationResult register_features(const Features& from, const Features& to, const PinholeCamera& camera,
                                     const geo::SensorMounting& mounting, const RelativePosePrior& prior,
                                     const RegistrationOptions& options) {
  if (auto p = options.check()) throw core::UsageError("vision: " + *p);
  if (auto p = camera.check()) throw core::UsageError("vision: " + *p);
  if (auto p = mounting.check()) throw core::UsageError("vision: mounting " + *p);
  const Matrix6d& P = prior.covariance;
  if (!P.allFinite() || !P.isApprox(P.transpose(), 1e-9) ||
      Eigen::SelfAdjointEigenSolver<Matrix6d>(P).eigenvalues().minCoeff() < -1e-12 * P.norm()) {
    throw core::UsageError(
        "vision: register_views: prior covariance is not symmetric positive semi-definite");
  }

  const geo::Pose3 T_bc = mounting.T_body_sensor();
  const geo::Pose3 T_cb = T_bc.inverse();
  const auto camera_of = [&](const geo::Pose3& T_b1_b2) { return T_cb * T_b1_b2 * T_bc; };
  const geo::Pose3 T_c1_c2_prior = camera_of(prior.T_from_to);

  RegistrationResult rejected;
  const double baseline_m = T_c1_c2_prior.p_m.norm();
  if (baseline_m < 1e-3) {
    rejected.status = RegistrationStatus::kNoBaseline;
    rejected.reason = "the prior's camera baseline is below 1 mm: the baseline direction is unobservable";
    return rejected;
  }

  rejected.features_from = from.size();
  rejected.features_to = to.size();
  if (from.size() < static_cast<std::size_t>(options.min_features) ||
      to.size() < static_cast<std::size_t>(options.min_features)) {
    rejected.status = RegistrationStatus::kTooFewFeatures;
    rejected.reason = "too few features: " + std::to_string(from.size()) + " and " +
                      std::to_string(to.size()) + " < " + std::to_string(options.min_features);
    return rejected;
  }
  std::vector<Eigen::Vector2d> x_from, x_to;
  for (const auto& px : from.pixels) x_from.push_back(camera.pixel_to_normalized(px));
  for (const auto& px : to.pixels) x_to.push_back(camera.pixel_to_normalized(px));

  // The prior in camera 1 and in the 5-DOF measurement space, covariances by first-order propagation.
  const Matrix6d J_cam = numeric_jacobian<6, 6>(
      [&](const Vector6d& d) {
        const geo::Pose3 T = camera_of(perturbed(prior.T_from_to, d));
        Vector6d y;
        y.head<3>() = T.p_m - T_c1_c2_prior.p_m;
        y.tail<3>() = log_so3(T_c1_c2_prior.q.conjugate() * T.q);
        return y;
      },
      1e-6);
  const Matrix6d cov_c1 = J_cam * P * J_cam.transpose();
  const FiveDof prior_five = five_dof_of(prior.T_from_to);
  const Eigen::Matrix<double, 5, 6> J_five = numeric_jacobian<5, 6>(
      [&](const Vector6d& d) {
        return five_dof_difference(prior_five, five_dof_of(perturbed(prior.T_from_to, d)));
      },
      1e-6);
  const Context context{camera, options,    from,       to,
                        x_from, x_to,       T_bc,       T_c1_c2_prior,
                        cov_c1, baseline_m, prior_five, J_five * P * J_five.transpose()};

  RegistrationResult constrained_result;
  if (options.use_prior_matching) {
    const auto matches =
        match_constrained(from, to, x_from, x_to, T_c1_c2_prior, cov_c1, camera.focal_px(), options.matching);
    constrained_result = attempt(context, matches, true);
    if (constrained_result.accepted() || !options.fallback_unconstrained) return constrained_result;
  }
  RegistrationResult result = attempt(context, match_unconstrained(from, to, options.matching), false);
  if (options.use_prior_matching && !result.accepted()) {
    result.reason = "pose-constrained: " + constrained_result.reason + "; unconstrained: " + result.reason;
  }
  return result;
}

}  // namespace auvkit::vision
