#include "geo/pose.h"

#include <gtest/gtest.h>

#include "geo/rotation.h"
#include "geo/tests/test_support.h"

namespace auvkit::geo {
namespace {

Pose3 random_pose(test_support::Sampler& rng) {
  return {from_roll_pitch_yaw(rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)),
          {rng.uniform(-100, 100), rng.uniform(-100, 100), rng.uniform(-100, 100)}};
}

TEST(Pose3, MapsBodyPointsIntoTheWorld) {
  // At (10, 20, 5) NED heading east: 1 m ahead is 1 m further east; 2 m to starboard is 2 m south.
  const Pose3 T_world_body{from_roll_pitch_yaw(0, 0, deg_to_rad(90)), {10, 20, 5}};
  EXPECT_LT((T_world_body * Eigen::Vector3d(1, 0, 0) - Eigen::Vector3d(10, 21, 5)).norm(), 1e-12);
  EXPECT_LT((T_world_body * Eigen::Vector3d(0, 2, 0) - Eigen::Vector3d(8, 20, 5)).norm(), 1e-12);
  // Directions do not pick up the translation.
  EXPECT_LT((T_world_body.rotate({1, 0, 0}) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-12);
}

TEST(Pose3, ComposeInverseAndRelativeAgree) {
  test_support::Sampler rng(11);
  for (int i = 0; i < 1000; ++i) {
    const Pose3 T_a_b = random_pose(rng), T_b_c = random_pose(rng);
    const Eigen::Vector3d x_c(rng.uniform(-10, 10), rng.uniform(-10, 10), rng.uniform(-10, 10));
    EXPECT_LT(((T_a_b * T_b_c) * x_c - T_a_b * (T_b_c * x_c)).norm(), 1e-10);
    EXPECT_TRUE(is_approx(T_a_b * T_a_b.inverse(), Pose3::identity(), 1e-10, 1e-12));
    EXPECT_TRUE(is_approx(T_a_b.inverse() * T_a_b, Pose3::identity(), 1e-10, 1e-12));
    EXPECT_LT((T_a_b.inverse() * (T_a_b * x_c) - x_c).norm(), 1e-10);
    // relative(T_w_a, T_w_b) is b seen from a: T_w_a * T_a_b = T_w_b.
    const Pose3 T_w_a = random_pose(rng), T_w_b = random_pose(rng);
    EXPECT_TRUE(is_approx(T_w_a * relative(T_w_a, T_w_b), T_w_b, 1e-10, 1e-12));
  }
}

TEST(Pose3, MatchesEigenIsometry) {
  test_support::Sampler rng(12);
  const Pose3 T_a_b = random_pose(rng), T_b_c = random_pose(rng);
  const Eigen::Isometry3d expected = T_a_b.isometry() * T_b_c.isometry();
  EXPECT_TRUE(expected.isApprox((T_a_b * T_b_c).isometry(), 1e-12));
  EXPECT_TRUE(is_approx(Pose3::from_isometry(T_a_b.isometry()), T_a_b, 1e-12, 1e-12));
  EXPECT_TRUE(T_a_b.isometry().inverse().isApprox(T_a_b.inverse().isometry(), 1e-12));
}

TEST(Pose3, LongChainsStayUnit) {
  const Pose3 step{from_roll_pitch_yaw(0.01, 0.02, 0.03), {1, 0, 0}};
  Pose3 T = Pose3::identity();
  for (int i = 0; i < 100000; ++i) T = T * step;
  EXPECT_NEAR(T.q.norm(), 1.0, 1e-14);
}

TEST(Pose3, IsApproxSeparatesTranslationAndRotation) {
  const Pose3 a{from_roll_pitch_yaw(0, 0, 0.5), {1, 2, 3}};
  EXPECT_TRUE(is_approx(a, a, 0, 0));
  EXPECT_FALSE(is_approx(a, Pose3{a.q, {1, 2, 3.01}}, 1e-3, 1));
  EXPECT_FALSE(is_approx(a, Pose3{from_roll_pitch_yaw(0, 0, 0.51), a.p_m}, 1, 1e-3));
}

}  // namespace
}  // namespace auvkit::geo
