#include "geo/rotation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geo/tests/test_support.h"

namespace auvkit::geo {
namespace {

constexpr double kPi = std::numbers::pi;

void expect_vector_near(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol = 1e-12) {
  EXPECT_LT((actual - expected).norm(), tol)
      << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

TEST(Rotation, HeadingEastMapsForwardToEast) {
  const Eigen::Quaterniond q_world_body = from_roll_pitch_yaw(0, 0, deg_to_rad(90));
  expect_vector_near(q_world_body * Eigen::Vector3d::UnitX(), {0, 1, 0});   // forward -> east
  expect_vector_near(q_world_body * Eigen::Vector3d::UnitY(), {-1, 0, 0});  // starboard -> south
  expect_vector_near(q_world_body * Eigen::Vector3d::UnitZ(), {0, 0, 1});   // down stays down
}

TEST(Rotation, PositivePitchIsNoseUp) {
  const double p = deg_to_rad(30);
  // Up is -z in NED.
  expect_vector_near(from_roll_pitch_yaw(0, p, 0) * Eigen::Vector3d::UnitX(), {std::cos(p), 0, -std::sin(p)});
}

TEST(Rotation, PositiveRollIsStarboardDown) {
  const double r = deg_to_rad(30);
  expect_vector_near(from_roll_pitch_yaw(r, 0, 0) * Eigen::Vector3d::UnitY(), {0, std::cos(r), std::sin(r)});
}

TEST(Rotation, AppliesRollThenPitchThenYaw) {
  const double r = deg_to_rad(30), p = deg_to_rad(20), y = deg_to_rad(90);
  // Heading east, nose up: forward points east and up, whatever the roll.
  expect_vector_near(from_roll_pitch_yaw(r, p, y) * Eigen::Vector3d::UnitX(), {0, std::cos(p), -std::sin(p)});
  // Heading east, rolled: starboard points south and down.
  expect_vector_near(from_roll_pitch_yaw(r, 0, y) * Eigen::Vector3d::UnitY(), {-std::cos(r), 0, std::sin(r)});
  const Eigen::Matrix3d R =
      (Eigen::AngleAxisd(y, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(p, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(r, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  EXPECT_LT((from_roll_pitch_yaw(r, p, y).toRotationMatrix() - R).norm(), 1e-15);
}

TEST(Rotation, RollPitchYawRoundTrips) {
  test_support::Sampler rng(7);
  for (int i = 0; i < 10000; ++i) {
    const RollPitchYaw a{rng.uniform(-kPi, kPi), rng.uniform(-kPi / 2 + 1e-6, kPi / 2 - 1e-6),
                         rng.uniform(-kPi, kPi)};
    const RollPitchYaw b = roll_pitch_yaw(from_roll_pitch_yaw(a));
    EXPECT_NEAR(angle_diff(b.roll_rad, a.roll_rad), 0.0, 1e-9);
    EXPECT_NEAR(b.pitch_rad, a.pitch_rad, 1e-9);
    EXPECT_NEAR(angle_diff(b.yaw_rad, a.yaw_rad), 0.0, 1e-9);
  }
}

TEST(Rotation, RollPitchYawIgnoresSignAndScaleOfQuaternion) {
  const Eigen::Quaterniond q = from_roll_pitch_yaw(0.1, -0.2, 2.5);
  const Eigen::Quaterniond minus_scaled(-3.0 * q.w(), -3.0 * q.x(), -3.0 * q.y(), -3.0 * q.z());
  const RollPitchYaw a = roll_pitch_yaw(minus_scaled);
  EXPECT_NEAR(a.roll_rad, 0.1, 1e-12);
  EXPECT_NEAR(a.pitch_rad, -0.2, 1e-12);
  EXPECT_NEAR(a.yaw_rad, 2.5, 1e-12);
}

TEST(Rotation, GimbalLockPutsTheVerticalRotationIntoYaw) {
  for (double pitch : {kPi / 2, -kPi / 2, kPi / 2 - 1e-12, -kPi / 2 + 1e-11}) {
    const Eigen::Quaterniond q = from_roll_pitch_yaw(0.3, pitch, 1.0);
    const RollPitchYaw a = roll_pitch_yaw(q);
    EXPECT_EQ(a.roll_rad, 0.0) << pitch;
    EXPECT_NEAR(a.pitch_rad, pitch, 1e-7);
    // yaw - roll (pitch up) or yaw + roll (pitch down) is what is defined at lock.
    EXPECT_NEAR(angle_diff(a.yaw_rad, pitch > 0 ? 1.0 - 0.3 : 1.0 + 0.3), 0.0, 1e-7);
    EXPECT_LT(from_roll_pitch_yaw(a).angularDistance(q), 1e-7);
  }
  // Near, but not at, lock the decomposition still reproduces the rotation.
  const Eigen::Quaterniond q = from_roll_pitch_yaw(0.3, kPi / 2 - 1e-6, 1.0);
  EXPECT_LT(from_roll_pitch_yaw(roll_pitch_yaw(q)).angularDistance(q), 1e-12);
  EXPECT_NEAR(roll_pitch_yaw(q).roll_rad, 0.3, 1e-6);
}

TEST(Angles, WrapPiIsHalfOpen) {
  EXPECT_EQ(wrap_pi(kPi), kPi);
  EXPECT_EQ(wrap_pi(-kPi), kPi);
  EXPECT_NEAR(wrap_pi(1.5 * kPi), -0.5 * kPi, 1e-15);
  EXPECT_NEAR(wrap_pi(-1.5 * kPi), 0.5 * kPi, 1e-15);
  EXPECT_NEAR(wrap_pi(2000 * kPi + 0.1), 0.1, 1e-11);
  EXPECT_EQ(wrap_pi(0.25), 0.25);
  EXPECT_TRUE(std::isnan(wrap_pi(NAN)));
}

TEST(Angles, WrapTwoPiIsAHeading) {
  EXPECT_NEAR(wrap_two_pi(-0.1), 2 * kPi - 0.1, 1e-15);
  EXPECT_EQ(wrap_two_pi(2 * kPi), 0.0);
  EXPECT_EQ(wrap_two_pi(-1e-20), 0.0);
  EXPECT_NEAR(wrap_two_pi(7 * kPi), kPi, 1e-12);
  EXPECT_LT(wrap_two_pi(-1e-17), 2 * kPi);
}

TEST(Angles, AngleDiffTakesTheShortWay) {
  EXPECT_NEAR(angle_diff(0.1, 2 * kPi - 0.1), 0.2, 1e-12);
  EXPECT_NEAR(angle_diff(deg_to_rad(-179), deg_to_rad(179)), deg_to_rad(2), 1e-12);
  EXPECT_NEAR(angle_diff(deg_to_rad(179), deg_to_rad(-179)), deg_to_rad(-2), 1e-12);
  EXPECT_NEAR(rad_to_deg(deg_to_rad(123.4)), 123.4, 1e-12);
}

}  // namespace
}  // namespace auvkit::geo
