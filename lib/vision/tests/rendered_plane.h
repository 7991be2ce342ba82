// A rendered scene whose answer is known by construction, for the camera pipeline's tests and benchmark
// (lib/vision/tests/registration_test.cpp, bench/vision_bench.cpp): a downward-looking camera over a
// textured plane z = 3 m (world NED). Each pixel (2x2 samples) is undistorted with OpenCV's
// cv::undistortPoints (independent of the code under test), its ray intersected with the plane, and the
// plane point shaded by a deterministic procedural texture (value noise at three scales plus light and
// dark blobs at two) with Gaussian noise of 2 grey levels.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <numbers>
#include <opencv2/core.hpp>
#include <vector>

#include "geo/mounting.h"
#include "geo/pose.h"
#include "vision/camera_model.h"
#include "vision/features.h"
#include "vision/registration.h"

namespace auvkit::vision::testscene {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kPlaneZ = 3.0;  // world z of the textured plane, metres below the vehicles
constexpr int kWidth = 320, kHeight = 240;
inline constexpr double kK[9] = {260, 0, 159.5, 0, 260, 119.5, 0, 0, 1};
inline constexpr double kD[5] = {-0.18, 0.04, 0.001, -0.0008, 0.0};

// The plane's texture at world (x, y); with period_m > 0 it repeats with that period in x and y.
double texture(double x, double y, double period_m);

// The camera looking straight down from the body origin.
const geo::SensorMounting& down_camera();

// Distorted pixels -> undistorted normalized coordinates, with OpenCV (the independent reference).
std::vector<cv::Point2d> opencv_undistort(const std::vector<cv::Point2d>& pixels);

// Where a normalized ray of the camera at T_world_camera meets the plane.
Eigen::Vector3d plane_point(const geo::Pose3& T_world_camera, const cv::Point2d& xn);

struct Image {
  static constexpr std::size_t kStride = kWidth + 3;  // a padded stride, as a RawImage step may be
  std::vector<std::uint8_t> bytes = std::vector<std::uint8_t>(kStride * kHeight, 0);
  GreyImageView view() const { return {kWidth, kHeight, kStride, bytes.data()}; }
};

// The view of the body at T_world_body (camera at `mounting`), with noise from noise_seed.
Image render(const geo::Pose3& T_world_body, double period_m, unsigned noise_seed,
             const geo::SensorMounting& mounting = down_camera());

geo::Pose3 body_pose(double x, double y, double z, double roll_deg, double pitch_deg, double yaw_deg);

PinholeCamera camera();

// The 5-DOF truth straight from CameraFactor's definition in posegraph/graph.h.
struct Truth {
  double azimuth, elevation;
  Eigen::Quaterniond q;
};
Truth truth_of(const geo::Pose3& T_w1, const geo::Pose3& T_w2);

// Navigation's relative pose: the truth off by (3, -2, 1) cm and 0.5 deg, covariance 5 cm and 1 deg.
RelativePosePrior prior_near(const geo::Pose3& T_w1, const geo::Pose3& T_w2);

}  // namespace auvkit::vision::testscene
