// Pinhole camera with OpenCV's plumb_bob distortion (k1, k2, p1, p2, k3), in the camera optical frame
// (x right, y down, z along the optical axis). Plain Eigen: a RawImage's foxglove.CameraCalibration
// (K 3x3 row-major, D = k1 k2 p1 p2 k3) fills it through from_calibration().
//
// With normalized coordinates (x, y) = (X / Z, Y / Z) and r^2 = x^2 + y^2, OpenCV's model is
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <span>
#include <string>

#include "geo/pose.h"

namespace auvkit::vision {

struct PinholeCamera {
  int width = 0;              // image width, pixels
  int height = 0;             // image height, pixels
  double fx = 0.0, fy = 0.0;  // focal lengths, pixels
  double cx = 0.0, cy = 0.0;  // principal point, pixels (OpenCV: pixel centres at integers)
  double k1 = 0.0, k2 = 0.0, p1 = 0.0, p2 = 0.0, k3 = 0.0;  // plumb_bob distortion, dimensionless

  // From a CameraCalibration: K row-major (fx 0 cx; 0 fy cy; 0 0 1) and D with 0 or 5 entries
  // (k1 k2 p1 p2 k3; fewer than 5 are padded with zeros as OpenCV does). Throws core::UsageError naming
  // the field when K is not a pinhole matrix (non-zero skew, K[2,2] != 1) or D has more than 5 entries.
  static PinholeCamera from_calibration(int width, int height, std::span<const double> K,
                                        std::span<const double> D);

  // "camera.fx = -3, must be > 0" or nullopt: positive size and focal lengths, finite coefficients.
  std::optional<std::string> check() const;

  // Distortion of normalized coordinates, and its inverse (iterative, as cv::undistortPoints, but run to
  // convergence: 1e-12 in normalized coordinates or 50 iterations).
  Eigen::Vector2d distort(const Eigen::Vector2d& xy_normalized) const;
  Eigen::Vector2d undistort(const Eigen::Vector2d& xy_distorted) const;

  // Pixel of a point in the camera frame; nullopt when it is not in front of the camera (Z <= 0).
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_camera_m) const;
  // Normalized undistorted coordinates (X / Z, Y / Z) of a pixel's ray.
  Eigen::Vector2d pixel_to_normalized(const Eigen::Vector2d& pixel) const;
  // Unit ray of a pixel in the camera frame.
  Eigen::Vector3d unproject(const Eigen::Vector2d& pixel) const;
  // Whether a pixel lies inside the image (with a margin in pixels).
  bool contains(const Eigen::Vector2d& pixel, double margin_px = 0.0) const;
  // Mean focal length, pixels: converts pixel noise into normalized coordinates.
  double focal_px() const { return 0.5 * (fx + fy); }
};

}  // namespace auvkit::vision
