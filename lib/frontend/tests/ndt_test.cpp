// NDT registration on a synthetic hull scene (tests/scene.h): two sonar views of the same line segments
// and blobs from poses whose relative pose is known by construction, with per-point noise, partial
// overlap and 10 % outliers. Tolerances and thresholds are stated per test; the figures printed are the
// ones docs/slam/frontends.md quotes.
#include "frontend/ndt.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <random>

#include "core/error.h"
#include "frontend/tests/scene.h"

namespace auvkit::frontend {
namespace {

using testing::relative;

const Planar kWorldA{0, 0, 0};
const Planar kWorldB{3.0, 2.0, 0.2};

struct Error {
  double translation_m, yaw_rad;
};
Error error_of(const Planar& estimate, const Planar& truth) {
  return {std::hypot(estimate.x_m - truth.x_m, estimate.y_m - truth.y_m),
          std::abs(std::remainder(estimate.yaw_rad - truth.yaw_rad, 2 * M_PI))};
}
double nees(const NdtResult& r, const Planar& truth) {
  const Eigen::Vector3d e(r.T_ref_scan.x_m - truth.x_m, r.T_ref_scan.y_m - truth.y_m,
                          std::remainder(r.T_ref_scan.yaw_rad - truth.yaw_rad, 2 * M_PI));
  return e.dot(r.information * e);
}

TEST(NdtOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(NdtOptions{}.check(), std::nullopt);
  NdtOptions o;
  o.cell_m = -1;
  ASSERT_TRUE(o.check());
  EXPECT_EQ(*o.check(), "ndt.cell_m = -1, must be > 0");
  o = {};
  o.min_normalised_score = 1.5;
  EXPECT_NE(o.check()->find("min_normalised_score"), std::string::npos);
  o = {};
  o.min_points_per_cell = 2;
  EXPECT_THROW(NdtMap({}, o), core::UsageError);
}

TEST(Ndt, NonFiniteInputIsAUsageError) {
  const std::vector<Eigen::Vector2d> ref{{0, 0}, {1, 0}, {0, 1}, {1, 1}};
  std::vector<Eigen::Vector2d> bad = ref;
  bad[2].x() = std::nan("");
  EXPECT_THROW(NdtMap(bad, NdtOptions{}), core::UsageError);
  const NdtMap map(ref, NdtOptions{});
  EXPECT_THROW(ndt_register(map, bad, {}), core::UsageError);
  EXPECT_THROW(ndt_register(map, ref, {0, std::nan(""), 0}), core::UsageError);
  // Points 10 km apart (a unit or frame mistake) would need 1e8 cells: refused, not allocated.
  const std::vector<Eigen::Vector2d> spread{{0, 0}, {1e4, 1e4}, {0, 1}};
  EXPECT_THROW(NdtMap(spread, NdtOptions{}), core::UsageError);
}

// One trial: views of the hull scene from A and B (seeded), a prior within +-0.5 m and +-0.1 rad of the
// truth (dead reckoning between revisits), registration of B's points (scan) to A's (reference).
struct Trial {
  NdtResult result;
  Planar truth;
  Error error;
  double register_ms = 0;  // ndt_register alone (the map is built once per reference keyframe)
};
Trial run_trial(unsigned seed, const NdtOptions& options, const Planar& prior_offset = {},
                bool random_prior = true) {
  static const auto scene = testing::hull_scene();
  std::mt19937 rng(100 + seed);
  const auto ref = testing::view(scene, kWorldA, rng);
  const auto scan = testing::view(scene, kWorldB, rng);
  const Planar truth = relative(kWorldA, kWorldB);
  std::uniform_real_distribution<double> ut(-0.5, 0.5), ua(-0.1, 0.1);
  Planar prior{truth.x_m + prior_offset.x_m, truth.y_m + prior_offset.y_m,
               truth.yaw_rad + prior_offset.yaw_rad};
  if (random_prior) prior.x_m += ut(rng), prior.y_m += ut(rng), prior.yaw_rad += ua(rng);
  const NdtMap map(ref, options);
  const auto t0 = std::chrono::steady_clock::now();
  Trial t{ndt_register(map, scan, prior), truth, {}};
  t.register_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  t.error = error_of(t.result.T_ref_scan, truth);
  return t;
}

constexpr int kTrials = 60;

// Expected values: the truth is T_A_B by construction; the point noise is 3 cm per axis, so a
// registration of ~100 matched points should land within a few centimetres and a few mrad. Tolerances
// (0.1 m, 0.025 rad) are about 5x the measured mean error; the NEES of a consistent 3-DOF estimate
// averages 3, and [1.5, 5] allows for the sampling spread of 60 trials and the model's approximations.
TEST(Ndt, RecoversPartialOverlapWithNoiseAndOutliersAndIsConsistent) {
  int accepted = 0;
  double nees_sum = 0, error_sum = 0, yaw_sum = 0, error_max = 0, ms_sum = 0;
  int points = 0, matched_min = 1 << 30;
  for (unsigned seed = 0; seed < kTrials; ++seed) {
    const Trial t = run_trial(seed, NdtOptions{});
    ms_sum += t.register_ms;
    points += t.result.scan_points;
    if (!t.result.accepted) continue;
    ++accepted;
    EXPECT_LT(t.error.translation_m, 0.1) << "seed " << seed;
    EXPECT_LT(t.error.yaw_rad, 0.025) << "seed " << seed;
    nees_sum += nees(t.result, t.truth);
    error_sum += t.error.translation_m;
    yaw_sum += t.error.yaw_rad;
    error_max = std::max(error_max, t.error.translation_m);
    matched_min = std::min(matched_min, t.result.matched);
  }
  const double mean_nees = nees_sum / std::max(1, accepted);
  std::printf(
      "accepted %d/%d, translation error mean %.4f max %.4f m, yaw error mean %.5f rad, NEES %.2f, "
      "matched min %d, %.0f scan points, %.2f ms per ndt_register (7 guesses, 2 levels)\n",
      accepted, kTrials, error_sum / std::max(1, accepted), error_max, yaw_sum / std::max(1, accepted),
      mean_nees, matched_min, static_cast<double>(points) / kTrials, ms_sum / kTrials);
  EXPECT_GE(accepted, kTrials - 3);
  EXPECT_GT(mean_nees, 1.5);
  EXPECT_LT(mean_nees, 5.0);
}

// A wrong pair (a different scene with the same statistics) and a pair without overlap (B's view moved to
// the part of the hull A never saw) are both rejected, from the same priors as the true pairs.
TEST(Ndt, WrongAndNonOverlappingPairsAreRejected) {
  static const auto scene = testing::hull_scene();
  const Planar truth = relative(kWorldA, kWorldB);
  double wrong_score = 0, far_score = 0;
  int wrong_matched = 0, far_matched = 0;
  for (unsigned seed = 0; seed < kTrials; ++seed) {
    std::mt19937 rng(500 + seed);
    const NdtMap map(testing::view(scene, kWorldA, rng), NdtOptions{});
    std::uniform_real_distribution<double> ut(-0.5, 0.5), ua(-0.1, 0.1);
    const Planar prior{truth.x_m + ut(rng), truth.y_m + ut(rng), truth.yaw_rad + ua(rng)};
    const NdtResult wrong =
        ndt_register(map, testing::view(testing::other_scene(1000 + seed), kWorldB, rng), prior);
    const NdtResult far = ndt_register(map, testing::view(scene, {13, -8, 0.5}, rng), prior);
    EXPECT_FALSE(wrong.accepted) << "seed " << seed << ": " << wrong.matched << " matched, score "
                                 << wrong.normalised_score;
    EXPECT_FALSE(far.accepted) << "seed " << seed << ": " << far.matched << " matched, score "
                               << far.normalised_score;
    EXPECT_FALSE(wrong.why.empty());
    wrong_score = std::max(wrong_score, wrong.normalised_score);
    far_score = std::max(far_score, far.normalised_score);
    wrong_matched = std::max(wrong_matched, wrong.matched);
    far_matched = std::max(far_matched, far.matched);
  }
  std::printf(
      "rejected: wrong scene score max %.3f matched max %d; no overlap score max %.3f matched max %d\n",
      wrong_score, wrong_matched, far_score, far_matched);
}

// Start 0.5 m and 0.4 rad (23 deg) off: at 10 m range the yaw alone moves points 4 m, beyond the basin
// of one guess even on the coarse level; the yaw guess +0.35 rad brings one start to within 0.05 rad.
TEST(Ndt, SeveralInitialGuessesRecoverALargeOffsetOneGuessCannot) {
  NdtOptions one_guess;
  one_guess.guess_offsets.clear();
  int several_ok = 0, one_ok = 0;
  for (unsigned seed = 0; seed < 10; ++seed) {
    const Planar offset{0.5, 0.0, -0.4};
    const Trial several = run_trial(seed, NdtOptions{}, offset, false);
    const Trial one = run_trial(seed, one_guess, offset, false);
    several_ok += several.result.accepted && several.error.translation_m < 0.1;
    one_ok += one.result.accepted && one.error.translation_m < 0.1;
  }
  std::printf("large offset: several guesses %d/10, one guess %d/10\n", several_ok, one_ok);
  EXPECT_GE(several_ok, 9);
  EXPECT_LE(one_ok, 3);
}

// Shifted grids against one grid over the same trials. Measured (docs/slam/frontends.md): the shifted
// grids' mean error is lower and far more registrations pass the acceptance thresholds (each point sees
// four Gaussians, so more points are matched); asserted only that the error is not higher and that more
// are accepted.
TEST(Ndt, ShiftedGridsAreAtLeastAsAccurateAsOneGrid) {
  NdtOptions one_grid;
  one_grid.shifted_grids = false;
  double shifted_sum = 0, one_sum = 0, shifted_max = 0, one_max = 0;
  int shifted_accepted = 0, one_accepted = 0;
  for (unsigned seed = 0; seed < kTrials; ++seed) {
    const Trial s = run_trial(seed, NdtOptions{});
    const Trial o = run_trial(seed, one_grid);
    shifted_sum += s.error.translation_m;
    one_sum += o.error.translation_m;
    shifted_max = std::max(shifted_max, s.error.translation_m);
    one_max = std::max(one_max, o.error.translation_m);
    shifted_accepted += s.result.accepted;
    one_accepted += o.result.accepted;
  }
  std::printf(
      "shifted grids: mean %.4f max %.4f m, %d accepted; one grid: mean %.4f max %.4f m, %d accepted\n",
      shifted_sum / kTrials, shifted_max, shifted_accepted, one_sum / kTrials, one_max, one_accepted);
  EXPECT_LE(shifted_sum, one_sum);
  EXPECT_GT(shifted_accepted, one_accepted);
}

TEST(Ndt, AcceptedResultBecomesAPlanarFactorAndARejectedOneThrows) {
  const Trial t = run_trial(3, NdtOptions{});
  ASSERT_TRUE(t.result.accepted) << t.result.why;
  const posegraph::PlanarFactor f = to_planar_factor(t.result, 17, 230);
  EXPECT_EQ(f.from, 17);
  EXPECT_EQ(f.to, 230);
  EXPECT_DOUBLE_EQ(f.dx_m, t.result.T_ref_scan.x_m);
  EXPECT_DOUBLE_EQ(f.dy_m, t.result.T_ref_scan.y_m);
  EXPECT_DOUBLE_EQ(f.dyaw_rad, t.result.T_ref_scan.yaw_rad);
  EXPECT_TRUE(f.information.isApprox(f.information.transpose()));
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(f.information).eigenvalues().minCoeff(), 0);
  EXPECT_EQ(f.kind, posegraph::EdgeKind::kLoopClosure);

  NdtResult rejected = t.result;
  rejected.accepted = false;
  rejected.why = "low score";
  EXPECT_THROW(to_planar_factor(rejected, 17, 230), core::UsageError);
}

TEST(Ndt, TooFewPointsIsRejectedWithTheReason) {
  const std::vector<Eigen::Vector2d> ref{{0, 0}, {0.1, 0}, {0, 0.1}, {0.1, 0.1}};
  const NdtMap map(ref, NdtOptions{});
  const NdtResult r = ndt_register(map, ref, {});
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.rejection, NdtRejection::kTooFewPoints);
  EXPECT_NE(r.why.find("4 points"), std::string::npos) << r.why;
}

}  // namespace
}  // namespace auvkit::frontend
