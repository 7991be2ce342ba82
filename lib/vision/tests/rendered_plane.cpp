#include "rendered_plane.h"

#include <algorithm>
#include <cmath>
#include <opencv2/calib3d.hpp>
#include <random>

#include "geo/rotation.h"

namespace auvkit::vision::testscene {
namespace {

double hash01(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  std::uint64_t h = static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ULL ^
                    static_cast<std::uint64_t>(iy) * 0xC2B2AE3D27D4EB4FULL ^ seed * 0x165667B19E3779F9ULL;
  h ^= h >> 33;
  h *= 0xff51afd7ed558ccdULL;
  h ^= h >> 33;
  h *= 0xc4ceb9fe1a85ec53ULL;
  h ^= h >> 33;
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

double value_noise(double x, double y, double cell, std::uint64_t seed) {
  const double gx = x / cell, gy = y / cell;
  const auto ix = static_cast<std::int64_t>(std::floor(gx)), iy = static_cast<std::int64_t>(std::floor(gy));
  double fx = gx - std::floor(gx), fy = gy - std::floor(gy);
  fx = fx * fx * (3 - 2 * fx);
  fy = fy * fy * (3 - 2 * fy);
  const double a = hash01(ix, iy, seed), b = hash01(ix + 1, iy, seed), c = hash01(ix, iy + 1, seed),
               d = hash01(ix + 1, iy + 1, seed);
  return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy - 0.5;
}

double blobs(double x, double y, double cell, std::uint64_t seed) {
  const auto ix = static_cast<std::int64_t>(std::floor(x / cell)),
             iy = static_cast<std::int64_t>(std::floor(y / cell));
  double sum = 0.0;
  for (std::int64_t j = iy - 1; j <= iy + 1; ++j) {
    for (std::int64_t i = ix - 1; i <= ix + 1; ++i) {
      const double cx = (i + hash01(i, j, seed)) * cell, cy = (j + hash01(i, j, seed + 1)) * cell;
      const double r = cell * (0.12 + 0.2 * hash01(i, j, seed + 2));
      const double sign = hash01(i, j, seed + 3) < 0.5 ? -1.0 : 1.0;
      sum += sign * std::exp(-((x - cx) * (x - cx) + (y - cy) * (y - cy)) / (2 * r * r));
    }
  }
  return sum;
}

// The undistorted rays of the 2x2 samples of every pixel (one camera: computed once).
const std::vector<cv::Point2d>& sample_rays() {
  static const std::vector<cv::Point2d> rays = [] {
    std::vector<cv::Point2d> samples;
    samples.reserve(4 * kWidth * kHeight);
    for (int v = 0; v < kHeight; ++v)
      for (int u = 0; u < kWidth; ++u)
        for (int s = 0; s < 4; ++s) samples.emplace_back(u - 0.25 + 0.5 * (s % 2), v - 0.25 + 0.5 * (s / 2));
    return opencv_undistort(samples);
  }();
  return rays;
}

}  // namespace

// The plane's texture at world (x, y); with period_m > 0 it repeats with that period in x and y.
double texture(double x, double y, double period_m) {
  if (period_m > 0) {
    x -= period_m * std::floor(x / period_m);
    y -= period_m * std::floor(y / period_m);
  }
  return 0.35 * value_noise(x, y, 0.5, 1) + 0.25 * value_noise(x, y, 0.15, 2) +
         0.15 * value_noise(x, y, 0.05, 3) + 0.5 * blobs(x, y, 0.12, 10) + 0.3 * blobs(x, y, 0.05, 20);
}

const geo::SensorMounting& down_camera() {
  static const geo::SensorMounting m{
      "down", Eigen::Vector3d::Zero(),
      geo::from_roll_pitch_yaw(0, -std::numbers::pi / 2, 0) * geo::q_fsd_optical()};
  return m;
}

// Distorted pixels -> undistorted normalized coordinates, with OpenCV (the independent reference).
std::vector<cv::Point2d> opencv_undistort(const std::vector<cv::Point2d>& pixels) {
  const cv::Matx33d K(kK[0], 0, kK[2], 0, kK[4], kK[5], 0, 0, 1);
  const std::vector<double> D(kD, kD + 5);
  std::vector<cv::Point2d> out;
  cv::undistortPoints(pixels, out, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 100, 1e-14));
  return out;
}

// Where a normalized ray of the camera at T_world_camera meets the plane.
Eigen::Vector3d plane_point(const geo::Pose3& T_world_camera, const cv::Point2d& xn) {
  const Eigen::Vector3d ray = T_world_camera.rotate(Eigen::Vector3d(xn.x, xn.y, 1.0));
  return T_world_camera.p_m + (kPlaneZ - T_world_camera.p_m.z()) / ray.z() * ray;
}

Image render(const geo::Pose3& T_world_body, double period_m, unsigned noise_seed,
             const geo::SensorMounting& mounting) {
  const geo::Pose3 T_world_camera = T_world_body * mounting.T_body_sensor();
  const std::vector<cv::Point2d>& xn = sample_rays();
  std::mt19937 rng(noise_seed);
  std::normal_distribution<double> noise(0.0, 2.0);
  Image img;
  for (int v = 0; v < kHeight; ++v) {
    for (int u = 0; u < kWidth; ++u) {
      double sum = 0.0;
      for (int s = 0; s < 4; ++s) {
        const Eigen::Vector3d p =
            plane_point(T_world_camera, xn[(static_cast<std::size_t>(v) * kWidth + u) * 4 + s]);
        sum += texture(p.x(), p.y(), period_m);
      }
      const double g = 128.0 + 90.0 * sum / 4.0 + noise(rng);
      img.bytes[static_cast<std::size_t>(v) * Image::kStride + u] =
          static_cast<std::uint8_t>(std::clamp(std::lround(g), 0L, 255L));
    }
  }
  return img;
}

geo::Pose3 body_pose(double x, double y, double z, double roll_deg, double pitch_deg, double yaw_deg) {
  return {geo::from_roll_pitch_yaw(roll_deg * kDeg, pitch_deg * kDeg, yaw_deg * kDeg), {x, y, z}};
}

PinholeCamera camera() { return PinholeCamera::from_calibration(kWidth, kHeight, kK, kD); }

Truth truth_of(const geo::Pose3& T_w1, const geo::Pose3& T_w2) {
  const geo::Pose3 T = geo::relative(T_w1, T_w2);
  return {std::atan2(T.p_m.y(), T.p_m.x()), std::atan2(-T.p_m.z(), std::hypot(T.p_m.x(), T.p_m.y())), T.q};
}

RelativePosePrior prior_near(const geo::Pose3& T_w1, const geo::Pose3& T_w2) {
  // Navigation's relative pose: the truth off by (3, -2, 1) cm and 0.5 deg, covariance 5 cm and 1 deg.
  RelativePosePrior prior;
  prior.T_from_to = geo::relative(T_w1, T_w2);
  prior.T_from_to.p_m += Eigen::Vector3d(0.03, -0.02, 0.01);
  prior.T_from_to.q =
      prior.T_from_to.q * Eigen::AngleAxisd(0.5 * kDeg, Eigen::Vector3d(0.3, -0.5, 0.8).normalized());
  prior.covariance.setZero();
  prior.covariance.diagonal() << 0.05 * 0.05, 0.05 * 0.05, 0.05 * 0.05, std::pow(kDeg, 2), std::pow(kDeg, 2),
      std::pow(kDeg, 2);
  return prior;
}

}  // namespace auvkit::vision::testscene
