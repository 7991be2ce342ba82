// Two-view geometry between camera 1 (the `from` image) and camera 2 (the `to` image), in normalized
// undistorted coordinates of the optical frame (PinholeCamera::pixel_to_normalized):
//   - descriptor matching, unconstrained (Lowe's ratio test and a mutual check) or pose-constrained
//     (HAUV, Eustice et al.: the navigation prior's relative pose and covariance predict the epipolar
//     band in which a feature's match must lie; the ratio test then runs only among the candidates inside
//     it, so a repetitive texture no longer makes every match ambiguous);
//   - model selection between a homography (the hull or seabed is locally planar) and an essential matrix
//     with Torr's GRIC, each fitted with RANSAC (OpenCV calib3d), and the relative pose of the winner.
// Poses: T_c1_c2 is camera 2's pose in camera 1 (geo::Pose3 naming), so a point maps as
//   X_2 = R_c1_c2^T (X_1 - p_c1_c2),  and the essential matrix is E = [t_21]x R_21 with
//   R_21 = R_c1_c2^T, t_21 = -R_c1_c2^T p_c1_c2, x_2^T E x_1 = 0.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "geo/pose.h"
#include "vision/features.h"

namespace auvkit::vision {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

struct MatchOptions {
  double ratio = 0.8;           // Lowe's ratio: best / second-best descriptor distance below it; default 0.8
  double gate_sigma = 3.0;      // epipolar gate half-width in standard deviations of the predicted
                                // epipolar distance (prior covariance plus pixel noise); default 3
  double pixel_sigma_px = 1.0;  // keypoint position noise used by the gate, pixels; default 1
  double min_depth_m = 0.05;    // a candidate triangulated with the prior must lie at least this far in
                                // front of both cameras, metres; default 0.05
  double max_depth_m = 0.0;     // ... and at most this far (0 = unbounded); a known stand-off (DVL range
                                // to the hull) bounds the band to a segment; default 0

  std::optional<std::string> check() const;
};

struct Match {
  int from = 0;  // index into the first image's features
  int to = 0;    // index into the second image's features
  float descriptor_distance = 0.0F;
};

// Brute-force L2 matching with the ratio test and a mutual best-match check.
std::vector<Match> match_unconstrained(const Features& from, const Features& to, const MatchOptions& options);

// Pose-constrained matching. x_from / x_to: normalized coordinates of every feature (same order as the
// features). T_c1_c2_prior and its covariance (6x6, order (dp, dtheta): dp added to p_c1_c2 in camera 1,
// dtheta the right perturbation q_c1_c2 exp(dtheta)). A candidate must lie inside the gate and triangulate
// inside the depth range; among the candidates of a feature the ratio test applies (a single candidate is
// accepted); of several features claiming one match the closest in descriptor distance keeps it.
std::vector<Match> match_constrained(const Features& from, const Features& to,
                                     const std::vector<Eigen::Vector2d>& x_from,
                                     const std::vector<Eigen::Vector2d>& x_to,
                                     const geo::Pose3& T_c1_c2_prior, const Matrix6d& covariance_c1,
                                     double focal_px, const MatchOptions& options);

enum class TwoViewModel { kNone, kHomography, kEssential };
const char* to_string(TwoViewModel model);

struct ModelOptions {
  double ransac_threshold_px = 1.5;  // RANSAC inlier threshold, pixels; default 1.5
  double ransac_confidence = 0.999;  // RANSAC confidence; default 0.999
  double gric_sigma_px = 1.0;        // noise of a correct correspondence in GRIC, pixels; default 1
  int min_correspondences = 8;       // fewer putative matches: no model; default 8

  std::optional<std::string> check() const;
};

// Torr's Geometric Robust Information Criterion for r = 4 dimensional data (two image points):
//   GRIC = sum_i min(e_i^2 / sigma^2, 2 (r - d)) + ln(r) d n + ln(r n) k
// with d the dimension of the model's manifold (homography 2, essential 3) and k its parameter count
// (8, 5). e_i^2 are the squared geometric errors (in units of sigma^2 already divided out).
double gric(const std::vector<double>& normalized_squared_errors, int manifold_dim, int parameters);

struct ModelSelection {
  TwoViewModel model = TwoViewModel::kNone;
  double gric_homography = 0.0;
  double gric_essential = 0.0;
  std::vector<bool> inliers;  // of the chosen model, one per correspondence
  std::size_t inlier_count = 0;
  // Relative pose from the chosen model, translation of unit length; nullopt when none is in front of
  // both cameras.
  std::optional<geo::Pose3> T_c1_c2;
};

// Fits both models with RANSAC, scores them with GRIC over all correspondences and decomposes the winner
// (homography: the decomposition with the points in front of both cameras closest to `prior`, when
// given; the essential matrix's pose when none is valid). Fewer than min_correspondences: model kNone.
ModelSelection select_model(const std::vector<Eigen::Vector2d>& x1, const std::vector<Eigen::Vector2d>& x2,
                            double focal_px, const ModelOptions& options,
                            const std::optional<geo::Pose3>& T_c1_c2_prior = std::nullopt);

}  // namespace auvkit::vision
