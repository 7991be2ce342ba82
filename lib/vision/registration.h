// Camera registration of two keyframes into a 5-DOF pose-graph constraint (HAUV, docs/slam/camera.md):
//   CLAHE + SIFT in both images -> pose-constrained matching from the navigation prior (unconstrained
//   matching as the fallback) -> homography vs essential matrix by GRIC, RANSAC -> two-view bundle
//   adjustment -> baseline azimuth/elevation and relative rotation in `from`'s body frame, with covariance.
//
// Frames: images in the camera optical frame; the mounting gives T_body_camera; the prior and the result
// are in body frames (T_from_to = T_world_from^-1 T_world_to). With a lever arm the body-frame baseline
// direction depends on the unknown scale; the prior's baseline length (navigation) fixes it:
//   p_b1_b2 = R_bc (s u_c) + p_bc - R_b1_b2 p_bc,  s = |p_c1_c2| of the prior
// which is exact when the lever arm is zero.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>

#include "geo/mounting.h"
#include "geo/pose.h"
#include "posegraph/graph.h"
#include "vision/camera_model.h"
#include "vision/features.h"
#include "vision/two_view.h"
#include "vision/two_view_ba.h"

namespace auvkit::vision {

// The navigation's relative pose of the two keyframes and its covariance, order (dp, dtheta): dp added to
// p_from_to in `from`'s body frame, dtheta the right perturbation q_from_to exp(dtheta) (the tangent order
// of posegraph::RelativePoseEdge).
struct RelativePosePrior {
  geo::Pose3 T_from_to;
  Matrix6d covariance = Matrix6d::Identity();
};

struct RegistrationOptions {
  FeatureOptions features;
  MatchOptions matching;
  ModelOptions model;
  BundleAdjustmentOptions bundle_adjustment;
  bool use_prior_matching = true;      // pose-constrained matching first; default true
  bool fallback_unconstrained = true;  // unconstrained matching when the constrained one is not accepted;
                                       // default true
  int min_features = 30;               // per image, fewer: rejected; default 30
  int min_inliers = 30;                // bundle-adjusted inliers needed to accept; default 30
  double min_inlier_ratio = 0.3;       // inliers / putative matches needed to accept; default 0.3
  double max_rms_px = 2.0;             // bundle adjustment RMS reprojection error allowed, pixels; default 2
  // The constraint must agree with the prior: chi^2 of their difference (5 DOF, covariances summed) at
  // most this (20.5 = 99.9 %); 0 disables the check. Default 20.5.
  double max_prior_chi2 = 20.5;

  std::optional<std::string> check() const;
};

enum class RegistrationStatus {
  kAccepted,
  kTooFewFeatures,
  kNoBaseline,  // the prior's camera baseline is below 1 mm: no direction to measure
  kTooFewMatches,
  kTooFewInliers,
  kLowInlierRatio,
  kBundleAdjustmentFailed,
  kHighReprojectionError,
  kInconsistentWithPrior,
};
const char* to_string(RegistrationStatus status);

struct RegistrationResult {
  RegistrationStatus status = RegistrationStatus::kTooFewFeatures;
  std::string reason;  // why it was rejected ("too few inliers: 12 < 30"), empty when accepted
  TwoViewModel model = TwoViewModel::kNone;
  double gric_homography = 0.0, gric_essential = 0.0;
  bool prior_matching_used = false;  // whether the accepted (or last tried) matches were pose-constrained
  std::size_t features_from = 0, features_to = 0;
  std::size_t putative_matches = 0;  // of the matching that produced the result
  std::size_t inliers = 0;           // bundle-adjusted correspondences
  double rms_px = 0.0;
  double prior_chi2 = 0.0;  // disagreement with the prior (see max_prior_chi2)
  // The constraint (from/to keys 0: the caller sets them) and its covariance in the factor's order
  // (azimuth, elevation, rx, ry, rz); present when accepted.
  std::optional<posegraph::CameraFactor> factor;
  Eigen::Matrix<double, 5, 5> covariance = Eigen::Matrix<double, 5, 5>::Zero();
  // The estimate in camera 1 (unit baseline), when bundle adjustment ran.
  std::optional<TwoViewEstimate> camera_estimate;

  bool accepted() const { return status == RegistrationStatus::kAccepted; }
};

// The 5-DOF measurement (azimuth, elevation, q_from_to) of a relative body pose, as CameraFactor defines it.
struct FiveDof {
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
  Eigen::Quaterniond q_from_to = Eigen::Quaterniond::Identity();
};
FiveDof five_dof_of(const geo::Pose3& T_from_to);

// Registers image_from against image_to (both seen by `camera` mounted at `mounting`). Throws
// core::UsageError for invalid options, camera, mounting, image views, or a prior covariance that is not
// symmetric positive semi-definite; every data-driven failure is a rejected result with its reason.
RegistrationResult register_views(const GreyImageView& image_from, const GreyImageView& image_to,
                                  const PinholeCamera& camera, const geo::SensorMounting& mounting,
                                  const RelativePosePrior& prior, const RegistrationOptions& options);

// The same from features already extracted (options.features unused): a keyframe registered against
// several partners extracts its features once.
RegistrationResult register_features(const Features& from, const Features& to, const PinholeCamera& camera,
                                     const geo::SensorMounting& mounting, const RelativePosePrior& prior,
                                     const RegistrationOptions& options);

}  // namespace auvkit::vision
