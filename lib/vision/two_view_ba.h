// Two-view bundle adjustment (Ceres): the relative rotation, the unit baseline direction (a 2-DOF sphere
// manifold: two views fix the baseline's direction, not its length) and one 3-D point per correspondence,
// camera 1 at the origin. Residuals are the reprojection errors in both images, whitened by the pixel noise
// and under a Huber loss. The covariance of (direction, rotation) comes from ceres::Covariance, which
// eliminates the points (the Schur complement of the normal equations).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "geo/pose.h"

namespace auvkit::vision {

struct BundleAdjustmentOptions {
  double pixel_sigma_px = 1.0;  // keypoint noise that whitens the residuals, pixels; default 1
  double huber_px = 2.0;        // Huber loss width, pixels (residuals beyond it count linearly); default 2
  int max_iterations = 50;      // Levenberg-Marquardt iterations; default 50
  // Scale the covariance by the a-posteriori variance factor s^2 = 2 cost / (m - n) when s^2 > 1 (the
  // keypoints were noisier than pixel_sigma_px); never shrinks it. Default true.
  bool scale_by_variance_factor = true;

  std::optional<std::string> check() const;
};

struct TwoViewEstimate {
  // Camera 2's pose in camera 1 with |p_m| = 1: p_m is the baseline direction in camera 1.
  geo::Pose3 T_c1_c2;
  // Covariance of (du, dtheta): du the change of the unit direction (3 ambient components, rank 2:
  // nothing along the direction itself), dtheta the right perturbation q_c1_c2 exp(dtheta).
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double rms_px = 0.0;           // RMS reprojection error of the points used, pixels
  double variance_factor = 1.0;  // s^2 = 2 cost / (m - n) (whitened units)
  std::size_t points = 0;        // correspondences that triangulated in front of both cameras
  std::vector<bool> used;        // per input correspondence
};

// x1, x2: normalized coordinates of the (inlier) correspondences; T_c1_c2_initial from model selection
// (its translation is normalized). nullopt when fewer than 6 points triangulate in front of both cameras,
// when the solver fails or when the covariance is rank-deficient (a zero baseline, a degenerate scene).
std::optional<TwoViewEstimate> refine_two_view(const std::vector<Eigen::Vector2d>& x1,
                                               const std::vector<Eigen::Vector2d>& x2,
                                               const geo::Pose3& T_c1_c2_initial, double focal_px,
                                               const BundleAdjustmentOptions& options);

}  // namespace auvkit::vision
