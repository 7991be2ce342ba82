// OpenCV calib3d (findHomography, findEssentialMat, recoverPose, decomposeHomographyMat) is this file's
// only heavy dependency; matching is plain Eigen.
#include "vision/two_view.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/calib3d.hpp>
#include <sstream>

#include "core/error.h"

namespace auvkit::vision {
namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}

Eigen::Quaterniond exp_so3(const Eigen::Vector3d& w) {
  const double a = w.norm();
  if (a < 1e-12) return Eigen::Quaterniond(1, 0.5 * w.x(), 0.5 * w.y(), 0.5 * w.z()).normalized();
  return Eigen::Quaterniond(Eigen::AngleAxisd(a, w / a));
}

// E = [t_21]x R_21 of T_c1_c2 perturbed by (dp, dtheta).
Eigen::Matrix3d essential_of(const geo::Pose3& T_c1_c2, const Eigen::Matrix<double, 6, 1>& delta) {
  const Eigen::Matrix3d R12 = (T_c1_c2.q * exp_so3(delta.tail<3>())).toRotationMatrix();
  const Eigen::Vector3d p12 = T_c1_c2.p_m + delta.head<3>();
  const Eigen::Matrix3d R21 = R12.transpose();
  return skew(-R21 * p12) * R21;
}

// Squared L2 distances between all descriptor rows: |a|^2 + |b|^2 - 2 a.b.
Eigen::MatrixXf descriptor_distances_sq(const Features& a, const Features& b) {
  const Eigen::VectorXf na = a.descriptors.rowwise().squaredNorm();
  const Eigen::VectorXf nb = b.descriptors.rowwise().squaredNorm();
  Eigen::MatrixXf d = -2.0F * (a.descriptors * b.descriptors.transpose());
  d.colwise() += na;
  d.rowwise() += nb.transpose();
  return d.cwiseMax(0.0F);
}

void require_descriptors(const Features& a, const Features& b) {
  if (a.descriptors.rows() != static_cast<Eigen::Index>(a.size()) ||
      b.descriptors.rows() != static_cast<Eigen::Index>(b.size()) ||
      (a.size() > 0 && b.size() > 0 && a.descriptors.cols() != b.descriptors.cols())) {
    throw core::UsageError("vision: matching: features and descriptors differ in count or length");
  }
}

// Of several matches claiming one `to` feature, the closest in descriptor distance keeps it.
std::vector<Match> unique_targets(std::vector<Match> matches, std::size_t to_count) {
  std::vector<int> owner(to_count, -1);
  for (std::size_t k = 0; k < matches.size(); ++k) {
    int& o = owner[static_cast<std::size_t>(matches[k].to)];
    if (o < 0 || matches[k].descriptor_distance < matches[static_cast<std::size_t>(o)].descriptor_distance) {
      o = static_cast<int>(k);
    }
  }
  std::vector<Match> out;
  for (int o : owner) {
    if (o >= 0) out.push_back(matches[static_cast<std::size_t>(o)]);
  }
  std::sort(out.begin(), out.end(), [](const Match& x, const Match& y) { return x.from < y.from; });
  return out;
}

}  // namespace

std::optional<std::string> MatchOptions::check() const {
  std::ostringstream s;
  if (!(ratio > 0.0 && ratio <= 1.0)) {
    s << "match.ratio = " << ratio << ", must be in (0, 1]";
  } else if (!(gate_sigma > 0.0)) {
    s << "match.gate_sigma = " << gate_sigma << ", must be > 0";
  } else if (!(pixel_sigma_px > 0.0)) {
    s << "match.pixel_sigma_px = " << pixel_sigma_px << ", must be > 0";
  } else if (!(min_depth_m >= 0.0)) {
    s << "match.min_depth_m = " << min_depth_m << ", must be >= 0";
  } else if (!(max_depth_m == 0.0 || max_depth_m > min_depth_m)) {
    s << "match.max_depth_m = " << max_depth_m << ", must be 0 (unbounded) or > min_depth_m";
  } else {
    return std::nullopt;
  }
  return s.str();
}

std::optional<std::string> ModelOptions::check() const {
  std::ostringstream s;
  if (!(ransac_threshold_px > 0.0)) {
    s << "model.ransac_threshold_px = " << ransac_threshold_px << ", must be > 0";
  } else if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0)) {
    s << "model.ransac_confidence = " << ransac_confidence << ", must be in (0, 1)";
  } else if (!(gric_sigma_px > 0.0)) {
    s << "model.gric_sigma_px = " << gric_sigma_px << ", must be > 0";
  } else if (min_correspondences < 8) {
    s << "model.min_correspondences = " << min_correspondences << ", must be >= 8";
  } else {
    return std::nullopt;
  }
  return s.str();
}

const char* to_string(TwoViewModel model) {
  switch (model) {
    case TwoViewModel::kHomography:
      return "homography";
    case TwoViewModel::kEssential:
      return "essential";
    case TwoViewModel::kNone:
      break;
  }
  return "none";
}

std::vector<Match> match_unconstrained(const Features& from, const Features& to,
                                       const MatchOptions& options) {
  if (auto problem = options.check()) throw core::UsageError("vision: " + *problem);
  require_descriptors(from, to);
  if (from.size() < 2 || to.size() < 2) return {};
  const Eigen::MatrixXf d2 = descriptor_distances_sq(from, to);
  const float ratio_sq = static_cast<float>(options.ratio * options.ratio);
  std::vector<Match> out;
  for (Eigen::Index i = 0; i < d2.rows(); ++i) {
    Eigen::Index best = 0;
    float best_d = std::numeric_limits<float>::max(), second_d = best_d;
    for (Eigen::Index j = 0; j < d2.cols(); ++j) {
      const float d = d2(i, j);
      if (d < best_d) {
        second_d = best_d;
        best_d = d;
        best = j;
      } else if (d < second_d) {
        second_d = d;
      }
    }
    if (!(best_d < ratio_sq * second_d)) continue;
    Eigen::Index back = 0;
    d2.col(best).minCoeff(&back);
    if (back != i) continue;  // mutual check
    out.push_back({static_cast<int>(i), static_cast<int>(best), std::sqrt(best_d)});
  }
  return out;
}

std::vector<Match> match_constrained(const Features& from, const Features& to,
                                     const std::vector<Eigen::Vector2d>& x_from,
                                     const std::vector<Eigen::Vector2d>& x_to,
                                     const geo::Pose3& T_c1_c2_prior, const Matrix6d& covariance_c1,
                                     double focal_px, const MatchOptions& options) {
  if (auto problem = options.check()) throw core::UsageError("vision: " + *problem);
  require_descriptors(from, to);
  if (x_from.size() != from.size() || x_to.size() != to.size()) {
    throw core::UsageError("vision: match_constrained: normalized coordinates and features differ in count");
  }
  if (!(focal_px > 0.0)) throw core::UsageError("vision: match_constrained: focal_px must be > 0");
  if (from.size() == 0 || to.size() == 0) return {};

  // The algebraic epipolar error e = x2^T E x1 to first order in the prior's perturbation:
  //   var(e) = g^T Sigma g + sigma_n^2 (|(E x1)_12|^2 + |(E^T x2)_12|^2)
  // with g_k = x2^T (dE/dk) x1 (derivatives by central differences; E is smooth in the pose) and the
  // second term the image noise (sigma_n in normalized units), as in the Sampson error.
  const Eigen::Matrix<double, 6, 1> zero = Eigen::Matrix<double, 6, 1>::Zero();
  const Eigen::Matrix3d E = essential_of(T_c1_c2_prior, zero);
  Eigen::Matrix3d dE[6];
  const double scale = std::max(T_c1_c2_prior.p_m.norm(), 1e-3);
  for (int k = 0; k < 6; ++k) {
    const double h = (k < 3 ? 1e-6 * scale : 1e-6);
    Eigen::Matrix<double, 6, 1> d = zero;
    d[k] = h;
    dE[k] = (essential_of(T_c1_c2_prior, d) - essential_of(T_c1_c2_prior, -d)) / (2.0 * h);
  }
  const double sigma_n = options.pixel_sigma_px / focal_px;
  const double gate_sq = options.gate_sigma * options.gate_sigma;
  const Eigen::Matrix3d R21 = T_c1_c2_prior.q.toRotationMatrix().transpose();
  const Eigen::Vector3d t21 = -R21 * T_c1_c2_prior.p_m;

  std::vector<Eigen::Vector3d> w_to(to.size());  // E^T x2
  for (std::size_t j = 0; j < to.size(); ++j) w_to[j] = E.transpose() * x_to[j].homogeneous();

  const Eigen::MatrixXf d2 = descriptor_distances_sq(from, to);
  const float ratio_sq = static_cast<float>(options.ratio * options.ratio);
  std::vector<Match> out;
  std::vector<float> d_row(to.size());
  for (std::size_t i = 0; i < from.size(); ++i) {
    const Eigen::Vector3d x1 = x_from[i].homogeneous();
    const Eigen::Vector3d v0 = E * x1;
    Eigen::Matrix<double, 3, 6> V;
    for (int k = 0; k < 6; ++k) V.col(k) = dE[k] * x1;
    // g = x2^T V, so g Sigma g^T = x2^T (V Sigma V^T) x2: one 3x3 form per candidate.
    const Eigen::Matrix3d M = V * covariance_c1 * V.transpose();
    const double noise_1 = sigma_n * sigma_n * v0.head<2>().squaredNorm();
    const Eigen::Vector3d Rx1 = R21 * x1;
    for (std::size_t j = 0; j < to.size(); ++j)
      d_row[j] = d2(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j));
    int best = -1;
    float best_d = std::numeric_limits<float>::max(), second_d = best_d;
    for (std::size_t j = 0; j < to.size(); ++j) {
      // A candidate no closer in descriptor than the second best changes neither: skip its geometry.
      const float d = d_row[j];
      if (!(d < second_d)) continue;
      const Eigen::Vector3d x2 = x_to[j].homogeneous();
      const double e = x2.dot(v0);
      const double var = x2.dot(M * x2) + noise_1 + sigma_n * sigma_n * w_to[j].head<2>().squaredNorm();
      if (!(e * e <= gate_sq * var)) continue;
      // Depths along both rays with the prior: z2 x2 = z1 R21 x1 + t21, least squares in (z1, z2):
      // the 2x2 normal equations [a b; b c] z = r, solved in closed form.
      const double a = Rx1.squaredNorm(), b = -Rx1.dot(x2), c = x2.squaredNorm();
      const double r0 = -Rx1.dot(t21), r1 = x2.dot(t21);
      const double det = a * c - b * b;
      if (!(det > 0.0)) continue;  // exactly parallel rays: no depth
      const double z1 = (c * r0 - b * r1) / det, z2 = (a * r1 - b * r0) / det;
      if (!(z1 >= options.min_depth_m && z2 >= options.min_depth_m)) continue;
      if (options.max_depth_m > 0.0 && (z1 > options.max_depth_m || z2 > options.max_depth_m)) continue;
      if (d < best_d) {
        second_d = best_d;
        best_d = d;
        best = static_cast<int>(j);
      } else {
        second_d = d;
      }
    }
    if (best < 0) continue;
    if (second_d < std::numeric_limits<float>::max() && !(best_d < ratio_sq * second_d)) continue;
    out.push_back({static_cast<int>(i), best, std::sqrt(best_d)});
  }
  return unique_targets(std::move(out), to.size());
}

double gric(const std::vector<double>& e2, int manifold_dim, int parameters) {
  constexpr double kDataDim = 4.0;
  const double cap = 2.0 * (kDataDim - manifold_dim);
  double sum = 0.0;
  for (double e : e2) sum += std::min(e, cap);
  const double n = static_cast<double>(e2.size());
  return sum + std::log(kDataDim) * manifold_dim * n + std::log(kDataDim * n) * parameters;
}

ModelSelection select_model(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                            double focal_px, const ModelOptions& options,
                            const std::optional<geo::Pose3>& T_c1_c2_prior) {
  if (auto problem = options.check()) throw core::UsageError("vision: " + *problem);
  if (x1.size() != x2.size()) throw core::UsageError("vision: select_model: point lists differ in length");
  if (!(focal_px > 0.0)) throw core::UsageError("vision: select_model: focal_px must be > 0");
  ModelSelection out;
  const std::size_t n = x1.size();
  if (n < static_cast<std::size_t>(options.min_correspondences)) return out;

  std::vector<cv::Point2d> p1(n), p2(n);
  for (std::size_t i = 0; i < n; ++i) {
    p1[i] = {x1[i].x(), x1[i].y()};
    p2[i] = {x2[i].x(), x2[i].y()};
  }
  const double threshold = options.ransac_threshold_px / focal_px;
  const double sigma = options.gric_sigma_px / focal_px;
  const double sigma_sq = sigma * sigma;

  cv::Mat h_mask, e_mask;
  const cv::Mat H =
      cv::findHomography(p1, p2, cv::RANSAC, threshold, h_mask, 2000, options.ransac_confidence);
  const cv::Mat E = cv::findEssentialMat(p1, p2, 1.0, cv::Point2d(0, 0), cv::RANSAC,
                                         options.ransac_confidence, threshold, e_mask);
  const double inf = std::numeric_limits<double>::infinity();
  out.gric_homography = inf;
  out.gric_essential = inf;

  // Homography: (d_forward^2 + d_backward^2) / 4 approximates the geometric (reprojection) error, whose
  // expectation is (r - d) sigma^2 = 2 sigma^2 for a correct match (the transfer errors are twice that).
  Eigen::Matrix3d Hm;
  if (H.rows == 3 && H.cols == 3) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Hm(r, c) = H.at<double>(r, c);
    const Eigen::Matrix3d Hinv = Hm.inverse();
    std::vector<double> e2(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double f = ((Hm * x1[i].homogeneous()).hnormalized() - x2[i]).squaredNorm();
      const double b = ((Hinv * x2[i].homogeneous()).hnormalized() - x1[i]).squaredNorm();
      e2[i] = (std::isfinite(f) && std::isfinite(b)) ? 0.25 * (f + b) / sigma_sq : inf;
    }
    out.gric_homography = gric(e2, 2, 8);
  }
  // Essential matrix: the Sampson error approximates the geometric error (expectation sigma^2).
  Eigen::Matrix3d Em;
  if (E.rows >= 3 && E.rows % 3 == 0 && E.cols == 3) {  // several stacked solutions: take the first
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) Em(r, c) = E.at<double>(r, c);
    std::vector<double> e2(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d a = x1[i].homogeneous(), b = x2[i].homogeneous();
      const Eigen::Vector3d Ea = Em * a, Etb = Em.transpose() * b;
      const double num = b.dot(Ea);
      const double den = Ea.head<2>().squaredNorm() + Etb.head<2>().squaredNorm();
      e2[i] = den > 0.0 ? num * num / den / sigma_sq : inf;
    }
    out.gric_essential = gric(e2, 3, 5);
  }
  if (!std::isfinite(out.gric_homography) && !std::isfinite(out.gric_essential)) return out;
  out.model =
      out.gric_homography <= out.gric_essential ? TwoViewModel::kHomography : TwoViewModel::kEssential;
  const cv::Mat& mask = out.model == TwoViewModel::kHomography ? h_mask : e_mask;
  out.inliers.assign(n, false);
  for (std::size_t i = 0; i < n; ++i) {
    out.inliers[i] = mask.at<unsigned char>(static_cast<int>(i)) != 0;
    out.inlier_count += out.inliers[i] ? 1 : 0;
  }

  // Relative pose: OpenCV returns (R_21, t_21) with x2 ~ R_21 x1 + t_21; T_c1_c2 is its inverse.
  auto to_pose = [](const cv::Mat& R, const cv::Mat& t) {
    Eigen::Matrix3d R21;
    Eigen::Vector3d t21;
    for (int r = 0; r < 3; ++r) {
      t21[r] = t.at<double>(r);
      for (int c = 0; c < 3; ++c) R21(r, c) = R.at<double>(r, c);
    }
    geo::Pose3 T;
    T.q = Eigen::Quaterniond(R21.transpose()).normalized();
    T.p_m = (-R21.transpose() * t21).normalized();
    return T;
  };
  const cv::Mat K = cv::Mat::eye(3, 3, CV_64F);
  auto essential_pose = [&]() -> std::optional<geo::Pose3> {
    if (!std::isfinite(out.gric_essential)) return std::nullopt;
    cv::Mat R, t, pose_mask = e_mask.clone();
    if (cv::recoverPose(E.rowRange(0, 3), p1, p2, K, R, t, pose_mask) <= 0) return std::nullopt;
    return to_pose(R, t);
  };
  if (out.model == TwoViewModel::kEssential) {
    out.T_c1_c2 = essential_pose();
    return out;
  }
  std::vector<cv::Mat> Rs, ts, normals;
  cv::decomposeHomographyMat(H, K, Rs, ts, normals);
  std::vector<cv::Point2f> q1, q2;  // filterHomographyDecompByVisibleRefpoints takes float points only
  for (std::size_t i = 0; i < n; ++i) {
    if (out.inliers[i]) {
      q1.emplace_back(static_cast<float>(p1[i].x), static_cast<float>(p1[i].y));
      q2.emplace_back(static_cast<float>(p2[i].x), static_cast<float>(p2[i].y));
    }
  }
  std::vector<int> visible;
  cv::filterHomographyDecompByVisibleRefpoints(Rs, normals, q1, q2, visible);
  // Without a prior, two decompositions usually remain; the prior (direction and rotation) picks one.
  double best_score = inf;
  for (int k : visible) {
    const cv::Mat& t = ts[static_cast<std::size_t>(k)];
    if (cv::norm(t) < 1e-12) continue;
    const geo::Pose3 T = to_pose(Rs[static_cast<std::size_t>(k)], t);
    double score = 0.0;
    if (T_c1_c2_prior && T_c1_c2_prior->p_m.norm() > 0.0) {
      score = std::acos(std::clamp(T.p_m.dot(T_c1_c2_prior->p_m.normalized()), -1.0, 1.0)) +
              T.q.angularDistance(T_c1_c2_prior->q);
    }
    if (score < best_score) {
      best_score = score;
      out.T_c1_c2 = T;
    }
  }
  // No decomposition with the points in front of both cameras: the essential matrix's pose (bundle
  // adjustment refines either) rather than no pose at all.
  if (!out.T_c1_c2) out.T_c1_c2 = essential_pose();
  return out;
}

}  // namespace auvkit::vision
