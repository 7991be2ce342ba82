#include "eval/trajectory.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::eval {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr uint64_t kSecond = 1'000'000'000;

geo::Pose3 pose(double x, double y, double z, double yaw_rad = 0.0) {
  return {geo::from_roll_pitch_yaw(0, 0, yaw_rad), {x, y, z}};
}

// The unit square driven anticlockwise in plan view, one corner per second, facing along each leg.
Trajectory unit_square() {
  return {{0 * kSecond, pose(0, 0, 0, 0)},
          {1 * kSecond, pose(1, 0, 0, kPi / 2)},
          {2 * kSecond, pose(1, 1, 0, kPi)},
          {3 * kSecond, pose(0, 1, 0, -kPi / 2)}};
}

// Every pose carried by a world-frame transform: x -> R x + t, q -> q_R q.
Trajectory transformed(const Trajectory& t, const geo::Pose3& T) {
  Trajectory out;
  for (const StampedPose& p : t) out.push_back({p.stamp_ns, T * p.T_world_body});
  return out;
}

TrajectoryEvalOptions with_alignment(Alignment a) {
  TrajectoryEvalOptions o;
  o.alignment = a;
  o.rpe.clear();
  return o;
}

TEST(TrajectoryOptions, DefaultsValidate) {
  EXPECT_NO_THROW(TrajectoryEvalOptions{}.validate());
  RpeOptions bad;
  bad.delta = 0.0;
  EXPECT_THROW(bad.validate(), core::UsageError);
}

TEST(Ate, OfAShiftedSquareWithoutAlignmentIsTheShift) {
  const Trajectory truth = unit_square();
  const Trajectory est = transformed(truth, pose(3, 4, 0));
  const TrajectoryResult r = evaluate_trajectory(est, truth, with_alignment(Alignment::kNone));
  EXPECT_EQ(r.associated, 4u);
  // Every pose is off by (3, 4, 0): |e| = 5 for all four, so RMSE = mean = median = max = 5.
  EXPECT_NEAR(r.ate.translation_m.rmse, 5.0, 1e-12);
  EXPECT_NEAR(r.ate.translation_m.mean, 5.0, 1e-12);
  EXPECT_NEAR(r.ate.translation_m.median, 5.0, 1e-12);
  EXPECT_NEAR(r.ate.translation_m.max, 5.0, 1e-12);
  EXPECT_NEAR(r.ate.horizontal_m.rmse, 5.0, 1e-12);
  EXPECT_NEAR(r.ate.vertical_m.rmse, 0.0, 1e-12);
  EXPECT_NEAR(r.ate.rotation_rad.max, 0.0, 1e-12);
}

TEST(Ate, AfterRigidAlignmentOfARotatedShiftedSquareIsZero) {
  const Trajectory truth = unit_square();
  const geo::Pose3 offset{geo::from_roll_pitch_yaw(-0.35, 0.17, 0.52), {2, -1, 0.5}};
  const Trajectory est = transformed(truth, offset);
  for (Alignment a : {Alignment::kSE3, Alignment::kSim3, Alignment::kOrigin}) {
    const TrajectoryResult r = evaluate_trajectory(est, truth, with_alignment(a));
    EXPECT_NEAR(r.ate.translation_m.max, 0.0, 1e-9) << to_string(a);
    EXPECT_NEAR(r.ate.rotation_rad.max, 0.0, 1e-7) << to_string(a);
    EXPECT_NEAR(r.ate.transform.scale, 1.0, 1e-12) << to_string(a);
    // The alignment found is the inverse of the offset.
    EXPECT_TRUE(geo::is_approx(r.ate.transform.T_truth_estimate, offset.inverse(), 1e-9, 1e-7))
        << to_string(a);
  }
  // Unaligned, the error is the offset's effect on each corner: non-zero.
  EXPECT_GT(evaluate_trajectory(est, truth, with_alignment(Alignment::kNone)).ate.translation_m.min, 0.5);
}

TEST(Ate, FourDofAlignmentRemovesYawAndTranslationButNotRoll) {
  const Trajectory truth = unit_square();
  // Yaw and translation only: 4-DOF alignment removes it exactly.
  const Trajectory yawed = transformed(truth, {geo::from_roll_pitch_yaw(0, 0, 0.8), {-5, 2, 1}});
  const TrajectoryResult y = evaluate_trajectory(yawed, truth, with_alignment(Alignment::kFourDof));
  EXPECT_NEAR(y.ate.translation_m.max, 0.0, 1e-9);
  EXPECT_NEAR(y.ate.rotation_rad.max, 0.0, 1e-9);

  // A 60 degree roll: centred corners (x, y) = (+-0.5, +-0.5) become (x, y cos 60, y sin 60).
  // theta = atan2((1 - cos 60) sum x y, ...) = 0 since sum x y = 0 over the corners, so the yaw stays 0
  // and each corner keeps the residual |y| sqrt((1 - cos 60)^2 + sin^2 60) = |y| 2 sin 30 = 0.5,
  // horizontal part |y| (1 - cos 60) = 0.25, vertical part |y| sin 60 = 0.4330; and every attitude is
  // off by the roll, 60 degrees = pi / 3.
  const Trajectory rolled = transformed(truth, {geo::from_roll_pitch_yaw(kPi / 3, 0, 0), {2, -1, 0.5}});
  const TrajectoryResult r = evaluate_trajectory(rolled, truth, with_alignment(Alignment::kFourDof));
  EXPECT_NEAR(r.ate.translation_m.min, 0.5, 1e-12);
  EXPECT_NEAR(r.ate.translation_m.max, 0.5, 1e-12);
  EXPECT_NEAR(r.ate.horizontal_m.max, 0.25, 1e-12);
  EXPECT_NEAR(r.ate.vertical_m.max, 0.5 * std::sin(kPi / 3), 1e-12);
  EXPECT_NEAR(r.ate.rotation_rad.min, kPi / 3, 1e-12);
  EXPECT_NEAR(r.ate.rotation_rad.max, kPi / 3, 1e-12);
  // SE(3) alignment removes the roll too.
  EXPECT_NEAR(evaluate_trajectory(rolled, truth, with_alignment(Alignment::kSE3)).ate.translation_m.max, 0.0,
              1e-9);
}

TEST(Ate, Sim3AlignmentRecoversScale) {
  const Trajectory truth = unit_square();
  // Estimate = 2 R x + t: the alignment maps it back with scale 1/2.
  Trajectory est;
  const Eigen::Quaterniond R = geo::from_roll_pitch_yaw(0.1, 0.2, 0.3);
  for (const StampedPose& p : truth) {
    est.push_back(
        {p.stamp_ns, {R * p.T_world_body.q, 2.0 * (R * p.T_world_body.p_m) + Eigen::Vector3d(1, 2, 3)}});
  }
  const TrajectoryResult sim = evaluate_trajectory(est, truth, with_alignment(Alignment::kSim3));
  EXPECT_NEAR(sim.ate.transform.scale, 0.5, 1e-12);
  EXPECT_NEAR(sim.ate.translation_m.max, 0.0, 1e-9);
  EXPECT_NEAR(sim.ate.rotation_rad.max, 0.0, 1e-7);
  // Rigid alignment cannot undo the scale: the best rigid fit of the square of side 2 onto the one of
  // side 1 puts the centres and the axes together, leaving each corner c (centred, |c| = sqrt 0.5) at
  // |2 c - c| = sqrt 0.5 from its truth.
  const TrajectoryResult se3 = evaluate_trajectory(est, truth, with_alignment(Alignment::kSE3));
  EXPECT_NEAR(se3.ate.translation_m.rmse, std::sqrt(0.5), 1e-9);
}

TEST(Ate, AlignsOnTheFirstPairsOnlyWhenAsked) {
  // The estimate is right for three poses, then jumps 1 m north at the fourth. Aligned on the first
  // three, the jump stays visible whole: errors (0, 0, 0, 1).
  const Trajectory truth = unit_square();
  Trajectory est = transformed(truth, {geo::from_roll_pitch_yaw(0, 0, 0.4), {1, 1, 0}});
  // The alignment (exact on the first three) rotates this 1 m displacement but keeps its length.
  est[3].T_world_body.p_m += Eigen::Vector3d(1, 0, 0);
  TrajectoryEvalOptions o = with_alignment(Alignment::kSE3);
  o.alignment_pairs = 3;
  const TrajectoryResult r = evaluate_trajectory(est, truth, o);
  EXPECT_NEAR(r.ate.translation_error_m[0], 0.0, 1e-9);
  EXPECT_NEAR(r.ate.translation_error_m[2], 0.0, 1e-9);
  EXPECT_NEAR(r.ate.translation_error_m[3], 1.0, 1e-9);
}

TEST(Ate, RefusesAnAlignmentWithTooFewPairs) {
  Trajectory truth = unit_square();
  truth.resize(2);
  EXPECT_THROW(evaluate_trajectory(truth, truth, with_alignment(Alignment::kSE3)), core::InputError);
  EXPECT_NO_THROW(evaluate_trajectory(truth, truth, with_alignment(Alignment::kFourDof)));
  EXPECT_THROW(evaluate_trajectory(truth, Trajectory{}, with_alignment(Alignment::kNone)), core::InputError);
}

TEST(Association, InterpolatesPositionLinearlyAndRotationBySlerp) {
  const Trajectory truth = {{0, pose(0, 0, 0, 0)}, {kSecond, pose(2, 0, 0, kPi / 2)}};
  const Trajectory est = {{kSecond / 4, pose(0, 0, 0)}, {3 * kSecond / 2, pose(0, 0, 0)}};
  const Association a = associate(est, truth, {});
  ASSERT_EQ(a.pairs.size(), 1u);
  EXPECT_EQ(a.unmatched_estimates, 1u);  // 1.5 s is after the truth ends
  // s = 0.25: p = 0.25 (2, 0, 0) = (0.5, 0, 0); yaw = 0.25 * 90 deg = 22.5 deg = pi / 8.
  EXPECT_NEAR((a.pairs[0].truth.p_m - Eigen::Vector3d(0.5, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(geo::roll_pitch_yaw(a.pairs[0].truth.q).yaw_rad, kPi / 8, 1e-12);
}

TEST(Association, DoesNotInterpolateAcrossAGap) {
  const Trajectory truth = {{0, pose(0, 0, 0)}, {3 * kSecond, pose(3, 0, 0)}};
  const Trajectory est = {{kSecond, pose(1, 0, 0)}, {0, pose(0, 0, 0)}};  // any order
  AssociationOptions o;
  o.max_interpolation_gap_ns = kSecond;
  const Association a = associate(est, truth, o);
  ASSERT_EQ(a.pairs.size(), 1u);  // only the exact stamp at 0
  EXPECT_EQ(a.pairs[0].stamp_ns, 0u);
  o.max_interpolation_gap_ns = 3 * kSecond;
  EXPECT_EQ(associate(est, truth, o).pairs.size(), 2u);
}

TEST(Association, NearestIsOneToOneWithinTheTolerance) {
  const uint64_t ms = 1'000'000;
  const Trajectory truth = {{0, pose(0, 0, 0)}, {100 * ms, pose(1, 0, 0)}, {200 * ms, pose(2, 0, 0)}};
  AssociationOptions o;
  o.method = AssociationMethod::kNearest;
  o.max_time_difference_ns = 20 * ms;
  // 5 ms -> 0, 98 ms -> 100 ms (2 ms), 103 ms also nearest to 100 ms but 3 ms: loses it;
  // 160 ms: 40 ms from 200 ms, beyond the tolerance.
  const Trajectory est = {{5 * ms, pose(0, 0, 0)},
                          {98 * ms, pose(1, 0, 0)},
                          {103 * ms, pose(9, 0, 0)},
                          {160 * ms, pose(2, 0, 0)}};
  const Association a = associate(est, truth, o);
  ASSERT_EQ(a.pairs.size(), 2u);
  EXPECT_EQ(a.unmatched_estimates, 2u);
  EXPECT_EQ(a.pairs[0].stamp_ns, 5 * ms);
  EXPECT_EQ(a.pairs[1].stamp_ns, 98 * ms);
  EXPECT_DOUBLE_EQ(a.pairs[1].truth.p_m.x(), 1.0);
}

// Truth along north at 1 m/s, one pose a second for 10 s.
Trajectory straight_line(double speed_factor = 1.0, double yaw_rate = 0.0) {
  Trajectory t;
  for (int i = 0; i <= 10; ++i) t.push_back({i * kSecond, pose(speed_factor * i, 0, 0, yaw_rate * i)});
  return t;
}

Association pairs_of(const Trajectory& est, const Trajectory& truth) { return associate(est, truth, {}); }

TEST(Rpe, OfAScaleErrorIsTheExtraDistancePerDelta) {
  // The estimate runs 10 % fast: over 1 s it moves 1.1 m where the truth moves 1 m, E = (0.1, 0, 0).
  const Association a = pairs_of(straight_line(1.1), straight_line());
  const RpeResult r = relative_pose_error(a.pairs, {1.0, RpeUnit::kSeconds});
  EXPECT_EQ(r.translation_m.count, 10u);  // pairs (0,1) .. (9,10)
  EXPECT_NEAR(r.translation_m.rmse, 0.1, 1e-12);
  EXPECT_NEAR(r.translation_m.max, 0.1, 1e-12);
  EXPECT_NEAR(r.rotation_rad.max, 0.0, 1e-12);
  // Over 2 m of true path: pairs (0,2) .. (8,10), each 0.2 m off, a drift of 0.2 / 2 = 10 %.
  const RpeResult d = relative_pose_error(a.pairs, {2.0, RpeUnit::kMetres});
  EXPECT_EQ(d.translation_m.count, 9u);
  EXPECT_NEAR(d.translation_m.mean, 0.2, 1e-12);
  EXPECT_NEAR(d.drift_percent.mean, 10.0, 1e-10);
}

TEST(Rpe, IgnoresAConstantOffsetAndMeasuresHeadingDrift) {
  const Trajectory truth = straight_line();
  const Association shifted = pairs_of(transformed(truth, pose(5, 5, 1, 0.3)), truth);
  const RpeResult s = relative_pose_error(shifted.pairs, {1.0, RpeUnit::kSeconds});
  EXPECT_NEAR(s.translation_m.max, 0.0, 1e-12);
  EXPECT_NEAR(s.rotation_rad.max, 0.0, 1e-12);

  // Heading drifting at 0.01 rad/s: each 1 s pair's rotation error is 0.01 rad. The estimate's step is
  // (1, 0, 0) in the world, which its body frame at yaw 0.01 i sees as Rz(-0.01 i) (1, 0, 0), so the
  // translation error of pair (i, i+1) is |Rz(-0.01 i) e_x - e_x| = 2 sin(0.01 i / 2), largest for
  // i = 9: 2 sin(0.045) = 0.0899696.
  const Association drift = pairs_of(straight_line(1.0, 0.01), truth);
  const RpeResult r = relative_pose_error(drift.pairs, {1.0, RpeUnit::kSeconds});
  EXPECT_NEAR(r.rotation_rad.min, 0.01, 1e-12);
  EXPECT_NEAR(r.rotation_rad.max, 0.01, 1e-12);
  EXPECT_NEAR(r.translation_m.max, 2.0 * std::sin(0.045), 1e-12);
}

TEST(Rpe, SkipsPairsThatSpanAGap) {
  Trajectory truth;
  for (int s : {0, 1, 2, 10, 11}) truth.push_back({static_cast<uint64_t>(s) * kSecond, pose(s, 0, 0)});
  const Association a = pairs_of(truth, truth);
  // Pairs (0,1), (1,2), (10,11); (2,10) spans 8 s > 2 delta.
  EXPECT_EQ(relative_pose_error(a.pairs, {1.0, RpeUnit::kSeconds}).translation_m.count, 3u);
}

TEST(TrajectoryResult, ReportsRowsAndJson) {
  const Trajectory truth = straight_line();
  TrajectoryEvalOptions o;
  o.rpe = {{1.0, RpeUnit::kSeconds}, {5.0, RpeUnit::kMetres}};
  const TrajectoryResult r = evaluate_trajectory(straight_line(1.1), truth, o);
  const std::string text = r.brief();
  EXPECT_NE(text.find("ate.translation.rmse"), std::string::npos);
  EXPECT_NE(text.find("rpe[1s].translation.rmse"), std::string::npos);
  EXPECT_NE(text.find("rpe[5m].drift.mean"), std::string::npos);
  const auto j = r.to_json();
  EXPECT_EQ(j["associated"], 11);
  EXPECT_EQ(j["ate"]["alignment"], "none");
  // Errors 0.1 i for i = 0..10: RMSE = 0.1 sqrt(385 / 11) = 0.1 sqrt(35).
  EXPECT_NEAR(j["ate"]["translation_m"]["rmse"].get<double>(), 0.1 * std::sqrt(35.0), 1e-12);
  EXPECT_EQ(j["rpe"].size(), 2u);
  EXPECT_EQ(j["rpe"][1]["unit"], "m");
}

TEST(Alignment, ParsesNames) {
  EXPECT_EQ(parse_alignment("4dof"), Alignment::kFourDof);
  EXPECT_EQ(parse_alignment("sim3"), Alignment::kSim3);
  EXPECT_EQ(parse_association_method("nearest"), AssociationMethod::kNearest);
  EXPECT_THROW(parse_alignment("se2"), core::UsageError);
}

}  // namespace
}  // namespace auvkit::eval
