// Camera model, GRIC model selection and two-view bundle adjustment on synthetic correspondences whose
// answer is known by construction (points and poses chosen here, projected with the truth).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>

#include "core/error.h"
#include "vision/camera_model.h"
#include "vision/two_view.h"
#include "vision/two_view_ba.h"

namespace auvkit::vision {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

PinholeCamera test_camera() {
  const double K[9] = {260, 0, 159.5, 0, 262, 119.5, 0, 0, 1};
  const double D[5] = {-0.21, 0.06, 0.0012, -0.0007, -0.01};
  return PinholeCamera::from_calibration(320, 240, K, D);
}

TEST(CameraModel, ProjectMatchesOpenCvProjectPoints) {
  // OpenCV's projectPoints is the definition of plumb_bob we follow: it is the independent reference.
  const PinholeCamera cam = test_camera();
  const cv::Matx33d K(260, 0, 159.5, 0, 262, 119.5, 0, 0, 1);
  const std::vector<double> D = {-0.21, 0.06, 0.0012, -0.0007, -0.01};
  std::vector<cv::Point3d> pts;
  for (double x = -0.6; x <= 0.6; x += 0.2)
    for (double y = -0.45; y <= 0.45; y += 0.15) pts.emplace_back(x * 2.0, y * 2.0, 2.0);
  std::vector<cv::Point2d> ref;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), K, D, ref);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    const auto px = cam.project({pts[i].x, pts[i].y, pts[i].z});
    ASSERT_TRUE(px.has_value());
    EXPECT_NEAR(px->x(), ref[i].x, 1e-9);
    EXPECT_NEAR(px->y(), ref[i].y, 1e-9);
  }
  EXPECT_FALSE(cam.project({0.1, 0.1, -1.0}).has_value()) << "behind the camera";
  // And the inverse against cv::undistortPoints run to convergence.
  std::vector<cv::Point2d> normalized;
  cv::undistortPoints(ref, normalized, K, D, cv::noArray(), cv::noArray(),
                      cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-15));
  for (std::size_t i = 0; i < ref.size(); ++i) {
    const Eigen::Vector2d xn = cam.pixel_to_normalized({ref[i].x, ref[i].y});
    EXPECT_NEAR(xn.x(), normalized[i].x, 1e-8);
    EXPECT_NEAR(xn.y(), normalized[i].y, 1e-8);
    EXPECT_NEAR(xn.x(), pts[i].x / pts[i].z, 1e-8) << "the point we projected";
  }
}

TEST(CameraModel, UndistortionRoundTripsOverTheImage) {
  // pixel -> normalized -> project must return the pixel: 1e-6 px over the whole image, corners included.
  const PinholeCamera cam = test_camera();
  double worst = 0.0;
  for (double v = 0; v < 240; v += 7.5) {
    for (double u = 0; u < 320; u += 7.5) {
      const Eigen::Vector2d px(u, v);
      const Eigen::Vector3d ray = cam.unproject(px);
      EXPECT_NEAR(ray.norm(), 1.0, 1e-12);
      const auto back = cam.project(3.0 * ray);
      ASSERT_TRUE(back.has_value());
      worst = std::max(worst, (*back - px).norm());
    }
  }
  EXPECT_LT(worst, 1e-6);
}

TEST(CameraModel, CalibrationErrorsNameTheField) {
  const double K_skew[9] = {260, 1, 159.5, 0, 262, 119.5, 0, 0, 1};
  const double D[5] = {0, 0, 0, 0, 0};
  EXPECT_THROW(PinholeCamera::from_calibration(320, 240, K_skew, D), core::UsageError);
  const double K_neg[9] = {-260, 0, 159.5, 0, 262, 119.5, 0, 0, 1};
  try {
    PinholeCamera::from_calibration(320, 240, K_neg, D);
    FAIL() << "negative focal length accepted";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("camera.fx"), std::string::npos) << e.what();
  }
  const double D_short[2] = {-0.2, 0.05};  // padded with zeros, as OpenCV does
  const double K[9] = {260, 0, 159.5, 0, 262, 119.5, 0, 0, 1};
  EXPECT_EQ(PinholeCamera::from_calibration(320, 240, K, D_short).k3, 0.0);
  EXPECT_EQ(PinholeCamera::from_calibration(320, 240, K, D_short).k2, 0.05);
}

// A known relative pose (camera 2 in camera 1) and synthetic correspondences: points in camera 1 either on
// a tilted plane (Z = 3 + 0.2 X) or spread over depth 2..6 m, projected by the truth into both views with
// Gaussian pixel noise, plus a share of random outliers.
struct Synthetic {
  geo::Pose3 T_c1_c2;
  std::vector<Eigen::Vector2d> x1, x2;
};

geo::Pose3 true_relative_pose() {
  geo::Pose3 T;
  T.q = Eigen::AngleAxisd(6 * kDeg, Eigen::Vector3d::UnitZ()) *
        Eigen::AngleAxisd(-4 * kDeg, Eigen::Vector3d::UnitY()) *
        Eigen::AngleAxisd(3 * kDeg, Eigen::Vector3d::UnitX());
  T.p_m = Eigen::Vector3d(0.5, 0.1, 0.05);
  return T;
}

Synthetic make_correspondences(bool planar, std::size_t n, double noise_px, double outlier_share,
                               unsigned seed) {
  const double f = 260.0;
  Synthetic s;
  s.T_c1_c2 = true_relative_pose();
  const geo::Pose3 T_c2_c1 = s.T_c1_c2.inverse();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uni(-1.0, 1.0), depth(2.0, 6.0);
  std::normal_distribution<double> noise(0.0, noise_px / f);
  while (s.x1.size() < n) {
    const Eigen::Vector2d xn(0.6 * uni(rng), 0.45 * uni(rng));
    const double z = planar ? 3.0 / (1.0 - 0.2 * xn.x()) : depth(rng);  // Z = 3 + 0.2 X on the plane
    const Eigen::Vector3d X1 = z * xn.homogeneous();
    const Eigen::Vector3d X2 = T_c2_c1 * X1;
    const Eigen::Vector2d x2 = X2.head<2>() / X2.z();
    if (std::abs(x2.x()) > 0.6 || std::abs(x2.y()) > 0.45) continue;
    const bool outlier = std::uniform_real_distribution<double>(0, 1)(rng) < outlier_share;
    s.x1.push_back(xn + Eigen::Vector2d(noise(rng), noise(rng)));
    s.x2.push_back(outlier ? Eigen::Vector2d(0.6 * uni(rng), 0.45 * uni(rng))
                           : Eigen::Vector2d(x2 + Eigen::Vector2d(noise(rng), noise(rng))));
  }
  return s;
}

double angle_between(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

TEST(ModelSelection, PlanarSceneChoosesHomography) {
  const Synthetic s = make_correspondences(true, 200, 0.5, 0.2, 1);
  const ModelSelection m = select_model(s.x1, s.x2, 260.0, ModelOptions{});
  EXPECT_EQ(m.model, TwoViewModel::kHomography)
      << "GRIC H " << m.gric_homography << " E " << m.gric_essential;
  EXPECT_LT(m.gric_homography, m.gric_essential);
  // The decomposition picked with the (exact) prior is the true motion up to the noise.
  const ModelSelection with_prior = select_model(s.x1, s.x2, 260.0, ModelOptions{}, s.T_c1_c2);
  ASSERT_TRUE(with_prior.T_c1_c2.has_value());
  EXPECT_LT(angle_between(with_prior.T_c1_c2->p_m, s.T_c1_c2.p_m), 3 * kDeg);
  EXPECT_LT(with_prior.T_c1_c2->q.angularDistance(s.T_c1_c2.q), 3 * kDeg);
  // 160 of the 200 are correct by construction; with 0.5 px noise in both images and a 1.5 px threshold
  // on the one-way transfer error about 80 % of those fall inside (measured 125).
  EXPECT_GT(m.inlier_count, 110U);
  EXPECT_LT(m.inlier_count, 170U);
}

TEST(ModelSelection, ThreeDSceneChoosesEssential) {
  const Synthetic s = make_correspondences(false, 200, 0.5, 0.2, 2);
  const ModelSelection m = select_model(s.x1, s.x2, 260.0, ModelOptions{});
  EXPECT_EQ(m.model, TwoViewModel::kEssential) << "GRIC H " << m.gric_homography << " E " << m.gric_essential;
  ASSERT_TRUE(m.T_c1_c2.has_value());
  EXPECT_LT(angle_between(m.T_c1_c2->p_m, s.T_c1_c2.p_m), 3 * kDeg);
  EXPECT_LT(m.T_c1_c2->q.angularDistance(s.T_c1_c2.q), 3 * kDeg);  // RANSAC's minimal-sample model
}

TEST(ModelSelection, TooFewCorrespondencesGiveNoModel) {
  const Synthetic s = make_correspondences(false, 7, 0.5, 0.0, 3);
  EXPECT_EQ(select_model(s.x1, s.x2, 260.0, ModelOptions{}).model, TwoViewModel::kNone);
}

TEST(Gric, PenalisesTheLargerManifoldAtEqualResiduals) {
  // Equal (zero) residuals: GRIC = ln4 d n + ln(4n) k, so H (d 2, k 8) beats E (d 3, k 5) once
  // ln4 n > 3 ln(4n), i.e. for n >= 12 or so; worked by hand: n = 100 -> H 277.26 + 47.93, E 415.89 + 29.96.
  const std::vector<double> zeros(100, 0.0);
  EXPECT_NEAR(gric(zeros, 2, 8), 200 * std::log(4.0) + 8 * std::log(400.0), 1e-9);
  EXPECT_NEAR(gric(zeros, 3, 5), 300 * std::log(4.0) + 5 * std::log(400.0), 1e-9);
  // Outliers are capped at 2 (r - d): 4 for H, 2 for E.
  EXPECT_NEAR(gric(std::vector<double>(10, 1e6), 2, 8) - gric(std::vector<double>(10, 0.0), 2, 8), 40.0,
              1e-9);
}

// Error of an estimate against the truth in the estimate's minimal coordinates (2 along the sphere, 3 of
// rotation), with its 5x5 covariance.
struct Scored {
  double direction_error_deg, rotation_error_deg, chi2;
  Eigen::Matrix<double, 5, 1> error, sigma;
};
Scored score(const TwoViewEstimate& e, const geo::Pose3& truth) {
  const Eigen::Vector3d u = e.T_c1_c2.p_m;
  Eigen::Matrix<double, 3, 2> B;
  B.col(0) = u.unitOrthogonal();
  B.col(1) = u.cross(B.col(0));
  Eigen::Matrix<double, 5, 6> P = Eigen::Matrix<double, 5, 6>::Zero();
  P.topLeftCorner<2, 3>() = B.transpose();
  P.bottomRightCorner<3, 3>().setIdentity();
  const Eigen::Matrix<double, 5, 5> C = P * e.covariance * P.transpose();
  Eigen::Matrix<double, 6, 1> d;
  d.head<3>() = truth.p_m.normalized() - u;
  const Eigen::AngleAxisd aa(e.T_c1_c2.q.conjugate() * truth.q);
  d.tail<3>() = aa.angle() * aa.axis();
  Scored s;
  s.error = P * d;
  s.sigma = C.diagonal().cwiseSqrt();
  s.chi2 = s.error.dot(C.ldlt().solve(s.error));
  s.direction_error_deg = angle_between(u, truth.p_m) / kDeg;
  s.rotation_error_deg = e.T_c1_c2.q.angularDistance(truth.q) / kDeg;
  return s;
}

TEST(TwoViewBundleAdjustment, RecoversTheMotionWithAConsistentCovariance) {
  // 30 scenes, 0.5 px noise, BA told sigma 0.5 px: the errors must be small, and the covariance must be
  // right on average: mean chi2 over 5 DOF is 5 for a consistent estimator (tolerance [3, 7.5] for 30
  // trials: the sample mean of chi2_5 has standard deviation sqrt(10 / 30) = 0.58).
  BundleAdjustmentOptions options;
  options.pixel_sigma_px = 0.5;
  double chi2_sum = 0.0, worst_dir = 0.0, worst_rot = 0.0;
  const int trials = 30;
  for (int t = 0; t < trials; ++t) {
    const Synthetic s = make_correspondences(false, 150, 0.5, 0.0, 100 + t);
    // Start from a perturbed pose, as from RANSAC: 2 deg off in rotation, direction tilted.
    geo::Pose3 start = s.T_c1_c2;
    start.q = start.q * Eigen::AngleAxisd(2 * kDeg, Eigen::Vector3d(1, 1, 0).normalized());
    start.p_m = (s.T_c1_c2.p_m.normalized() + Eigen::Vector3d(0, 0.05, 0.03)).normalized();
    const auto e = refine_two_view(s.x1, s.x2, start, 260.0, options);
    ASSERT_TRUE(e.has_value()) << "trial " << t;
    const Scored sc = score(*e, s.T_c1_c2);
    chi2_sum += sc.chi2;
    worst_dir = std::max(worst_dir, sc.direction_error_deg);
    worst_rot = std::max(worst_rot, sc.rotation_error_deg);
    for (int k = 0; k < 5; ++k)
      EXPECT_LE(std::abs(sc.error[k]), 4.0 * sc.sigma[k]) << "trial " << t << " k " << k;
    // Per image point the RMS is sigma sqrt((m - n) / 2N) = 0.5 sqrt((N - 5) / 2N) = 0.348 px for N = 150.
    EXPECT_NEAR(e->rms_px, 0.348, 0.05) << "reprojection RMS from the noise put in";
  }
  const double mean_chi2 = chi2_sum / trials;
  std::printf(
      "two-view BA, 150 points, 0.5 px: worst direction error %.3f deg, rotation %.3f deg, mean chi2 %.2f\n",
      worst_dir, worst_rot, mean_chi2);
  EXPECT_LT(worst_dir, 1.0);
  EXPECT_LT(worst_rot, 0.5);
  EXPECT_GT(mean_chi2, 3.0);
  EXPECT_LT(mean_chi2, 7.5);
}

TEST(TwoViewBundleAdjustment, OptionsValidateAndDefaultsAreValid) {
  EXPECT_FALSE(BundleAdjustmentOptions{}.check().has_value());
  EXPECT_FALSE(ModelOptions{}.check().has_value());
  EXPECT_FALSE(MatchOptions{}.check().has_value());
  BundleAdjustmentOptions bad;
  bad.pixel_sigma_px = -1;
  ASSERT_TRUE(bad.check().has_value());
  EXPECT_EQ(*bad.check(), "ba.pixel_sigma_px = -1, must be > 0");
  MatchOptions m;
  m.max_depth_m = 0.01;
  EXPECT_TRUE(m.check().has_value());
}

}  // namespace
}  // namespace auvkit::vision
