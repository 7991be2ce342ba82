// The whole camera pipeline on rendered images whose answer is known by construction (rendered_plane.h: a
// downward-looking camera over a textured plane, rendered through OpenCV's undistortion), two known
// vehicle poses.
#include "vision/registration.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdint>
#include <ctime>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <random>

#include "core/error.h"
#include "geo/rotation.h"
#include "rendered_plane.h"

namespace auvkit::vision {
namespace {

using namespace testscene;

const geo::Pose3 kFrom = body_pose(0, 0, 0, 0, 0, 0);
const geo::Pose3 kTo = body_pose(0.5, 0.25, 0.08, 3, -2, 8);

TEST(Registration, PlanarPairGivesTheTrueFiveDofWithinItsCovariance) {
  const Image a = render(kFrom, 0.0, 1), b = render(kTo, 0.0, 2);
  const auto t0 = std::chrono::steady_clock::now();
  const std::clock_t c0 = std::clock();
  const RegistrationResult r = register_views(a.view(), b.view(), camera(), down_camera(),
                                              prior_near(kFrom, kTo), RegistrationOptions{});
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  const double cpu_ms = 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
  ASSERT_TRUE(r.accepted()) << to_string(r.status) << ": " << r.reason;
  ASSERT_TRUE(r.factor.has_value());
  EXPECT_EQ(r.model, TwoViewModel::kHomography) << "the scene is a plane";
  EXPECT_TRUE(r.prior_matching_used);
  EXPECT_GE(r.inliers, 100U);

  const Truth t = truth_of(kFrom, kTo);
  const Eigen::AngleAxisd rot(r.factor->q_from_to.conjugate() * t.q);
  Eigen::Matrix<double, 5, 1> err;
  err << std::remainder(t.azimuth - r.factor->azimuth_rad, 2 * std::numbers::pi),
      t.elevation - r.factor->elevation_rad, rot.angle() * rot.axis();
  const Eigen::Matrix<double, 5, 1> sigma = r.covariance.diagonal().cwiseSqrt();
  std::printf(
      "planar pair: %zu/%zu features, %zu putative, %zu inliers, rms %.3f px, az err %.3f deg, el err %.3f "
      "deg, "
      "rot err %.3f deg, sigmas %.3f %.3f %.3f %.3f %.3f deg, chi2 %.2f, GRIC H %.0f E %.0f, %.0f ms wall, "
      "%.0f ms CPU\n",
      r.features_from, r.features_to, r.putative_matches, r.inliers, r.rms_px, err[0] / kDeg, err[1] / kDeg,
      rot.angle() / kDeg, sigma[0] / kDeg, sigma[1] / kDeg, sigma[2] / kDeg, sigma[3] / kDeg, sigma[4] / kDeg,
      err.dot(r.covariance.ldlt().solve(err)), r.gric_homography, r.gric_essential, ms, cpu_ms);
  EXPECT_LT(std::abs(err[0]), 0.5 * kDeg);
  EXPECT_LT(std::abs(err[1]), 0.5 * kDeg);
  EXPECT_LT(rot.angle(), 0.5 * kDeg);
  for (int k = 0; k < 5; ++k) EXPECT_LE(std::abs(err[k]), 3.0 * sigma[k]) << "component " << k;
  // The information is the inverse of the covariance.
  EXPECT_TRUE((r.factor->information * r.covariance).isApprox(Eigen::Matrix<double, 5, 5>::Identity(), 1e-6));
}

TEST(Registration, LeverArmIsCorrectedWithThePriorBaselineLength) {
  // The camera 0.6 m forward, 0.1 m to starboard and 0.4 m below the body origin: the body-frame baseline
  // differs from the camera's by (I - R_from_to) p_body_camera, which needs the metric scale; the prior's
  // baseline length (3.6 cm off here) supplies it.
  const geo::SensorMounting arm{"down_arm", {0.6, 0.1, 0.4}, down_camera().q_body_sensor};
  const geo::Pose3 to = body_pose(0.5, 0.25, 0.08, 2, -3, 12);
  const Image a = render(kFrom, 0.0, 11, arm), b = render(to, 0.0, 12, arm);
  const RegistrationResult r =
      register_views(a.view(), b.view(), camera(), arm, prior_near(kFrom, to), RegistrationOptions{});
  ASSERT_TRUE(r.accepted()) << to_string(r.status) << ": " << r.reason;
  const Truth t = truth_of(kFrom, to);
  const double az_err = std::remainder(t.azimuth - r.factor->azimuth_rad, 2 * std::numbers::pi);
  const double el_err = t.elevation - r.factor->elevation_rad;
  const double rot_err = r.factor->q_from_to.angularDistance(t.q);
  std::printf(
      "lever arm: %zu inliers, az err %.3f deg, el err %.3f deg, rot err %.3f deg, sigma az %.3f el %.3f "
      "deg\n",
      r.inliers, az_err / kDeg, el_err / kDeg, rot_err / kDeg, std::sqrt(r.covariance(0, 0)) / kDeg,
      std::sqrt(r.covariance(1, 1)) / kDeg);
  EXPECT_LT(std::abs(az_err), 0.5 * kDeg);
  EXPECT_LT(std::abs(el_err), 0.5 * kDeg);
  EXPECT_LT(rot_err, 0.5 * kDeg);
  // The baseline-length uncertainty of the prior is part of the covariance: the truth is inside 3 sigma.
  EXPECT_LE(std::abs(az_err), 3.0 * std::sqrt(r.covariance(0, 0)));
  EXPECT_LE(std::abs(el_err), 3.0 * std::sqrt(r.covariance(1, 1)));
  // Without the correction (camera direction rotated into the body) the azimuth is off by several degrees:
  // the check above would catch a missing lever-arm term.
  const Eigen::Vector3d u_body_naive = arm.q_body_sensor * r.camera_estimate->T_c1_c2.p_m;
  EXPECT_GT(std::abs(std::remainder(t.azimuth - std::atan2(u_body_naive.y(), u_body_naive.x()),
                                    2 * std::numbers::pi)),
            2.0 * kDeg);
}

TEST(Registration, NonOverlappingImagesAreRejectedWithAReason) {
  const geo::Pose3 far =
      body_pose(8.0, 0.5, 0.0, 0, 0, 5);  // 8 m ahead: the footprints (2.8 m long) are apart
  const Image a = render(kFrom, 0.0, 3), b = render(far, 0.0, 4);
  const RegistrationResult r = register_views(a.view(), b.view(), camera(), down_camera(),
                                              prior_near(kFrom, far), RegistrationOptions{});
  std::printf("non-overlapping: %s: %s\n", to_string(r.status), r.reason.c_str());
  EXPECT_FALSE(r.accepted());
  EXPECT_FALSE(r.factor.has_value());
  EXPECT_FALSE(r.reason.empty());
}

TEST(Registration, WrongPriorIsRejectedNotTurnedIntoAConstraint) {
  // Navigation claims 30 deg more yaw and 0.4 m elsewhere, and is confident (2 cm, 0.5 deg).
  const Image a = render(kFrom, 0.0, 5), b = render(kTo, 0.0, 6);
  RelativePosePrior wrong = prior_near(kFrom, kTo);
  wrong.T_from_to.q = wrong.T_from_to.q * Eigen::AngleAxisd(30 * kDeg, Eigen::Vector3d::UnitZ());
  wrong.T_from_to.p_m += Eigen::Vector3d(-0.3, 0.25, 0.0);
  wrong.covariance.setZero();
  wrong.covariance.diagonal() << 4e-4, 4e-4, 4e-4, std::pow(0.5 * kDeg, 2), std::pow(0.5 * kDeg, 2),
      std::pow(0.5 * kDeg, 2);
  const RegistrationResult r =
      register_views(a.view(), b.view(), camera(), down_camera(), wrong, RegistrationOptions{});
  std::printf("wrong prior: %s: %s\n", to_string(r.status), r.reason.c_str());
  EXPECT_FALSE(r.accepted());
  EXPECT_FALSE(r.factor.has_value());
  // The unconstrained fallback finds the true motion, which the consistency check then refuses.
  EXPECT_EQ(r.status, RegistrationStatus::kInconsistentWithPrior) << r.reason;
  EXPECT_NE(r.reason.find("inconsistent with the navigation prior"), std::string::npos);
}

// Whether a match is right: the first pixel's ray meets the plane at a point that the truth projects
// within 2 px of the second pixel (both through OpenCV).
std::size_t count_correct(const std::vector<Match>& matches, const Features& fa, const Features& fb,
                          const geo::Pose3& T_w_c1, const geo::Pose3& T_w_c2) {
  const cv::Matx33d K(kK[0], 0, kK[2], 0, kK[4], kK[5], 0, 0, 1);
  const std::vector<double> D(kD, kD + 5);
  std::size_t correct = 0;
  for (const Match& m : matches) {
    const auto& pa = fa.pixels[static_cast<std::size_t>(m.from)];
    const Eigen::Vector3d p_w = plane_point(T_w_c1, opencv_undistort({cv::Point2d(pa.x(), pa.y())})[0]);
    const Eigen::Vector3d p_c2 = T_w_c2.inverse() * p_w;
    std::vector<cv::Point2d> px;
    cv::projectPoints(std::vector<cv::Point3d>{{p_c2.x(), p_c2.y(), p_c2.z()}}, cv::Vec3d(0, 0, 0),
                      cv::Vec3d(0, 0, 0), K, D, px);
    const auto& pb = fb.pixels[static_cast<std::size_t>(m.to)];
    if (std::hypot(px[0].x - pb.x(), px[0].y - pb.y()) < 2.0) ++correct;
  }
  return correct;
}

TEST(Registration, PoseConstrainedSearchKeepsMoreCorrectMatchesOnARepetitiveTexture) {
  // The texture repeats every 0.3 m (26 px at 3 m): the nearest and second-nearest descriptors are often
  // copies of one another, so the global ratio test drops the match; inside the epipolar band bounded by
  // the stand-off (2.6..3.4 m, as from the DVL range) only one copy remains.
  const double period = 0.3;
  const Image a = render(kFrom, period, 7), b = render(kTo, period, 8);
  const PinholeCamera cam = camera();
  const FeatureOptions fo;
  const Features fa = extract_features(a.view(), fo), fb = extract_features(b.view(), fo);
  std::vector<Eigen::Vector2d> xa, xb;
  for (const auto& p : fa.pixels) xa.push_back(cam.pixel_to_normalized(p));
  for (const auto& p : fb.pixels) xb.push_back(cam.pixel_to_normalized(p));
  const geo::Pose3 T_bc = down_camera().T_body_sensor();
  const geo::Pose3 T_w_c1 = kFrom * T_bc, T_w_c2 = kTo * T_bc;
  const RelativePosePrior prior = prior_near(kFrom, kTo);
  const geo::Pose3 T_c1_c2_prior = T_bc.inverse() * prior.T_from_to * T_bc;
  Matrix6d cov = prior.covariance;  // isotropic blocks: the same in camera axes
  MatchOptions mo;
  mo.min_depth_m = 2.6;
  mo.max_depth_m = 3.4;
  const auto constrained = match_constrained(fa, fb, xa, xb, T_c1_c2_prior, cov, cam.focal_px(), mo);
  const auto unconstrained = match_unconstrained(fa, fb, mo);
  const std::size_t good_c = count_correct(constrained, fa, fb, T_w_c1, T_w_c2);
  const std::size_t good_u = count_correct(unconstrained, fa, fb, T_w_c1, T_w_c2);
  std::printf(
      "repetitive texture: %zu/%zu features; constrained %zu correct of %zu, unconstrained %zu correct of "
      "%zu\n",
      fa.size(), fb.size(), good_c, constrained.size(), good_u, unconstrained.size());
  EXPECT_GE(good_c, good_u);
  EXPECT_GE(good_c, 50U);
}

TEST(Registration, BadInputsThrowUsageErrors) {
  const Image a = render(kFrom, 0.0, 1);
  GreyImageView bad = a.view();
  bad.stride_bytes = 10;  // shorter than a row
  EXPECT_THROW(register_views(bad, a.view(), camera(), down_camera(), prior_near(kFrom, kTo), {}),
               core::UsageError);
  RelativePosePrior indefinite = prior_near(kFrom, kTo);
  indefinite.covariance(0, 0) = -1.0;
  EXPECT_THROW(register_views(a.view(), a.view(), camera(), down_camera(), indefinite, {}), core::UsageError);
  RegistrationOptions o;
  o.min_inlier_ratio = 2.0;
  ASSERT_TRUE(o.check().has_value());
  EXPECT_EQ(*o.check(), "registration.min_inlier_ratio = 2, must be in [0, 1]");
  EXPECT_FALSE(RegistrationOptions{}.check().has_value());
}

}  // namespace
}  // namespace auvkit::vision
