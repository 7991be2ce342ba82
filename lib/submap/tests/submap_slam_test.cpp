// EKF submap SLAM on the synthetic survey of sim_world.h: consistency, the submap bounds, loop closure
// against dead reckoning, and bad input. Every expected value comes from the simulator's ground truth.
#include "submap/submap_slam.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/statistics.h"
#include "submap/tests/sim_world.h"

namespace auvkit::submap {
namespace {

using testsim::SimConfig;
using testsim::SimRun;

// Dead reckoning: the same filter and depth updates without sightings.
SubmapSlamResult dead_reckoning(const SimRun& run, const SubmapSlamOptions& options) {
  return run_submap_slam(run.inputs, {}, options);
}

// Dead-reckoned landmark map: every sighting put in world with the dead-reckoned pose at its stamp,
// averaged per true landmark (the simulator's labels: the best a map without association could do).
double dead_reckoned_landmark_rms_m(const SimRun& run, const SubmapSlamResult& dr) {
  std::vector<Eigen::Vector3d> sum(run.landmarks_world.size(), Eigen::Vector3d::Zero());
  std::vector<int> count(run.landmarks_world.size(), 0);
  for (std::size_t i = 0; i < run.sightings.size(); ++i) {
    const int j = run.sighting_landmark[i];
    if (j < 0) continue;
    const auto it = std::lower_bound(dr.trajectory.begin(), dr.trajectory.end(), run.sightings[i].stamp_ns,
                                     [](const auto& p, std::uint64_t t) { return p.first < t; });
    if (it == dr.trajectory.end()) continue;
    sum[j] += it->second * run.sightings[i].p_body_m;
    ++count[j];
  }
  double s2 = 0.0;
  int n = 0;
  for (std::size_t j = 0; j < sum.size(); ++j) {
    if (count[j] == 0) continue;
    s2 += (sum[j] / count[j] - run.landmarks_world[j]).squaredNorm();
    ++n;
  }
  return std::sqrt(s2 / n);
}

// RMS distance from each mapped landmark to the nearest true one.
double map_landmark_rms_m(const SimRun& run, const SubmapSlamResult& r) {
  double s2 = 0.0;
  for (const auto& l : r.landmarks) {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : run.landmarks_world) best = std::min(best, (l.p_world_m - t).squaredNorm());
    s2 += best;
  }
  return std::sqrt(s2 / static_cast<double>(r.landmarks.size()));
}

SubmapSlamOptions survey_options() {
  SubmapSlamOptions o;
  o.ekf.dvl_sigma_mps = 0.02;
  o.ekf.heading_random_walk_rad_per_sqrt_s = 2e-3;
  o.ekf.max_landmarks = 15;
  o.ekf.max_position_sigma_m = 2.0;
  return o;
}

TEST(SubmapSlamOptions, DefaultsValidate) {
  EXPECT_EQ(SubmapSlamOptions{}.check(), std::nullopt);
  SubmapSlamOptions o;
  o.ekf.max_position_sigma_m = -1;
  ASSERT_TRUE(o.check());
  EXPECT_NE(o.check()->find("submap.max_position_sigma_m = -1"), std::string::npos);
  o = {};
  o.min_shared = 0;
  EXPECT_NE(o.check()->find("min_shared"), std::string::npos);
}

TEST(SubmapSlam, LoopClosureWithTheFirstLegIsFusedAndBeatsDeadReckoning) {
  // The AHRS heading drifts 0.01 deg/s (4.3 deg by the end); the fifth leg revisits the first one's swath.
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SimConfig c;
    c.seed = seed;
    c.waypoints = testsim::lawnmower_with_revisit();
    c.heading_drift_rad_per_s = geo::deg_to_rad(0.01);
    const SimRun run = testsim::simulate(c);
    const SubmapSlamOptions o = survey_options();
    const auto start = std::chrono::steady_clock::now();
    const SubmapSlamResult r = run_submap_slam(run.inputs, run.sightings, o);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    SubmapSlamOptions no_loops = o;
    no_loops.min_shared = 1000;
    const SubmapSlamResult r_no_loops = run_submap_slam(run.inputs, run.sightings, no_loops);
    const SubmapSlamResult dr = dead_reckoning(run, o);
    ASSERT_EQ(r.trajectory.size(), run.truth.size());
    ASSERT_EQ(dr.trajectory.size(), run.truth.size());
    const double ate = testsim::ate_m(r.trajectory, run.truth);
    const double ate_no_loops = testsim::ate_m(r_no_loops.trajectory, run.truth);
    const double ate_dr = testsim::ate_m(dr.trajectory, run.truth);
    const double lm = map_landmark_rms_m(run, r);
    const double lm_dr = dead_reckoned_landmark_rms_m(run, dr);
    std::printf(
        "seed %d: %s\n  ATE slam %.3f m, without loop fusion %.3f m, dead reckoning %.3f m; "
        "landmarks slam %.3f m, dead reckoning %.3f m; %zu true; %.3f s\n",
        static_cast<int>(seed), r.brief().c_str(), ate, ate_no_loops, ate_dr, lm, lm_dr,
        run.landmarks_world.size(), seconds);
    // A fused closure between a submap of the first leg (0-80 s) and one of the revisit (from 433 s).
    const std::uint64_t t0 = run.truth.front().first;
    bool first_leg_closed = false;
    for (const LoopClosure& l : r.loop_candidates) {
      const bool older_first_leg = r.submaps[l.older_submap].start_stamp_ns < t0 + 80'000'000'000ULL;
      const bool newer_revisit = r.submaps[l.newer_submap].end_stamp_ns > t0 + 433'000'000'000ULL;
      first_leg_closed = first_leg_closed || (l.fused && older_first_leg && newer_revisit);
      EXPECT_EQ(l.fused, l.pairings >= o.min_shared);
    }
    EXPECT_TRUE(first_leg_closed) << "seed " << seed;
    EXPECT_GT(r.loop_closures_fused, 0u);
    EXPECT_EQ(r_no_loops.loop_closures_fused, 0u);
    // Clear margins (measured: ATE 0.15-0.17 of dead reckoning's, landmarks 0.13-0.46).
    EXPECT_LT(ate, 0.4 * ate_dr) << "seed " << seed;
    EXPECT_LT(ate, ate_no_loops) << "seed " << seed;
    EXPECT_LT(lm, 0.6 * lm_dr) << "seed " << seed;
  }
}

TEST(SubmapSlam, ClosesLoopsInADenserClutteredFieldWithEitherLocalAssociation) {
  // 80 landmarks 4 m apart and 0.6 clutter sightings a ping; the local association by JCBB or by
  // nearest neighbour (the map level always uses JCBB). Measured: both about 0.44 m ATE.
  double ate_jcbb = 0, ate_nn = 0, lm_jcbb = 0, lm_nn = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    SimConfig c;
    c.seed = seed;
    c.waypoints = testsim::lawnmower_with_revisit();
    c.heading_drift_rad_per_s = geo::deg_to_rad(0.01);
    c.landmarks = 80;
    c.min_separation_m = 4.0;
    c.clutter_per_ping = 0.6;
    const SimRun run = testsim::simulate(c);
    SubmapSlamOptions o = survey_options();
    const SubmapSlamResult r = run_submap_slam(run.inputs, run.sightings, o);
    const double ate_dr = testsim::ate_m(dead_reckoning(run, o).trajectory, run.truth);
    o.ekf.use_jcbb = false;
    const SubmapSlamResult nn = run_submap_slam(run.inputs, run.sightings, o);
    // Both close loops and beat dead reckoning clearly on this field.
    EXPECT_GT(r.loop_closures_fused, 0u) << "seed " << seed;
    EXPECT_GT(nn.loop_closures_fused, 0u) << "seed " << seed;
    EXPECT_LT(testsim::ate_m(r.trajectory, run.truth), 0.4 * ate_dr) << "seed " << seed;
    EXPECT_LT(testsim::ate_m(nn.trajectory, run.truth), 0.4 * ate_dr) << "seed " << seed;
    ate_jcbb += testsim::ate_m(r.trajectory, run.truth) / 3;
    ate_nn += testsim::ate_m(nn.trajectory, run.truth) / 3;
    lm_jcbb += map_landmark_rms_m(run, r) / 3;
    lm_nn += map_landmark_rms_m(run, nn) / 3;
  }
  std::printf("mean of 3 seeds: ATE JCBB %.3f m, nearest neighbour %.3f m; landmarks %.3f m vs %.3f m\n",
              ate_jcbb, ate_nn, lm_jcbb, lm_nn);
}

TEST(SubmapSlam, SubmapsAreBoundedByLandmarkCount) {
  SimConfig c;
  c.waypoints = testsim::lawnmower_no_revisit();
  const SimRun run = testsim::simulate(c);
  SubmapSlamOptions o = survey_options();
  o.ekf.max_landmarks = 6;
  o.ekf.max_position_sigma_m = 100.0;  // only the count ends a submap
  const SubmapSlamResult r = run_submap_slam(run.inputs, run.sightings, o);
  ASSERT_GE(r.submaps.size(), 5u);
  // A submap ends right after the ping that confirms its 6th landmark; one ping can confirm several.
  std::size_t max_ping = 0;
  for (std::size_t i = 0, n = 0; i < run.sightings.size(); ++i) {
    n = (i > 0 && run.sightings[i].stamp_ns == run.sightings[i - 1].stamp_ns) ? n + 1 : 1;
    max_ping = std::max(max_ping, n);
  }
  for (std::size_t k = 0; k < r.submaps.size(); ++k) {
    EXPECT_LE(r.submaps[k].landmarks, 6u + max_ping - 1) << "submap " << k;
    if (k + 1 < r.submaps.size()) {
      EXPECT_GE(r.submaps[k].landmarks, 6u) << "submap " << k;
      EXPECT_EQ(r.submaps[k].end_reason, "landmarks") << "submap " << k;
    }
  }
  // Consecutive submaps contiguous in time, covering the whole run.
  for (std::size_t k = 1; k < r.submaps.size(); ++k) {
    EXPECT_EQ(r.submaps[k].start_stamp_ns, r.submaps[k - 1].end_stamp_ns);
  }
  EXPECT_EQ(r.submaps.back().end_stamp_ns, run.truth.back().first);
}

TEST(SubmapSlam, SubmapsAreBoundedByVehicleUncertainty) {
  SimConfig c;
  c.waypoints = testsim::lawnmower_no_revisit();
  const SimRun run = testsim::simulate(c);
  SubmapSlamOptions o = survey_options();
  o.ekf.max_landmarks = 1000;  // only the uncertainty ends a submap
  o.ekf.max_position_sigma_m = 0.5;
  const SubmapSlamResult r = run_submap_slam(run.inputs, run.sightings, o);
  ASSERT_GE(r.submaps.size(), 3u);
  for (std::size_t k = 0; k + 1 < r.submaps.size(); ++k) {
    EXPECT_EQ(r.submaps[k].end_reason, "uncertainty") << "submap " << k;
    // Checked after every 0.5 s DVL step, so it ends just past the bound.
    EXPECT_GT(r.submaps[k].end_position_sigma_m, 0.5);
    EXPECT_LT(r.submaps[k].end_position_sigma_m, 0.55);
  }
}

TEST(SubmapSlam, BadInputIsANamedError) {
  SimConfig c;
  c.waypoints = {{0, 0}, {30, 0}};
  const SimRun run = testsim::simulate(c);
  posegraph::MissionInputs no_dvl = run.inputs;
  no_dvl.dvl.clear();
  EXPECT_THROW(run_submap_slam(no_dvl, run.sightings), core::InputError);
  posegraph::MissionInputs no_attitude = run.inputs;
  no_attitude.attitude.clear();
  EXPECT_THROW(run_submap_slam(no_attitude, run.sightings), core::InputError);
  ASSERT_GE(run.sightings.size(), 2u);
  auto bad = run.sightings;
  bad[1].p_body_m.x() = std::numeric_limits<double>::quiet_NaN();
  try {
    run_submap_slam(run.inputs, bad);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sighting 1 has a non-finite position"), std::string::npos);
  }
  bad = run.sightings;
  bad[0].covariance = -Eigen::Matrix3d::Identity();
  try {
    run_submap_slam(run.inputs, bad);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("sighting 0 has a covariance that is not positive definite"),
              std::string::npos);
  }
  SubmapSlamOptions o;
  o.fusion_sigma_m = 0;
  EXPECT_THROW(run_submap_slam(run.inputs, run.sightings, o), core::UsageError);
}

}  // namespace
}  // namespace auvkit::submap

namespace auvkit::submap {
namespace {
TEST(SubmapSlam, VehiclePositionNeesIsConsistent) {
  constexpr int kRuns = 10;
  SubmapSlamOptions o = survey_options();
  o.ekf.heading_random_walk_rad_per_sqrt_s = 1e-3;
  o.min_shared = 1000;   // no loop closure
  o.ekf.smooth = false;  // the filter's own covariance (the smoothed one: docs/slam/submaps.md#smoothing)
  std::vector<double> sum;
  std::size_t fused = 0;
  for (int seed = 1; seed <= kRuns; ++seed) {
    SimConfig c;
    c.seed = static_cast<std::uint64_t>(seed);
    c.waypoints = testsim::lawnmower_no_revisit();
    c.heading_walk_rad_per_sqrt_s = 1e-3;  // exactly the filter's model
    const SimRun run = testsim::simulate(c);
    const SubmapSlamResult r = run_submap_slam(run.inputs, run.sightings, o);
    fused += r.loop_closures_fused;
    ASSERT_EQ(r.trajectory.size(), run.truth.size());
    std::size_t sample = 0;
    for (std::size_t i = 20; i < r.trajectory.size(); i += 20, ++sample) {
      const Eigen::Vector3d e = r.trajectory[i].second.p_m - run.truth[i].second.p_m;
      const double nees = e.dot(r.trajectory_position_covariance[i].ldlt().solve(e));
      if (sum.size() <= sample) sum.push_back(0.0);
      sum[sample] += nees;
    }
  }
  const double lo = core::chi_square_quantile(0.025, 3 * kRuns) / kRuns;
  const double hi = core::chi_square_quantile(0.975, 3 * kRuns) / kRuns;
  int inside = 0;
  double mean = 0;
  for (double s : sum) {
    const double avg = s / kRuns;
    mean += avg / sum.size();
    inside += avg >= lo && avg <= hi;
    std::printf("%.2f ", avg);
  }
  std::printf("\nmean NEES %.2f, %d of %zu in [%.2f, %.2f]\n", mean, inside, sum.size(), lo, hi);
  EXPECT_EQ(fused, 0u);
  // The 95 % two-sided bounds of the run-averaged NEES (chi2 with 3 kRuns dof, divided by kRuns):
  // a consistent filter stays inside at most times and its time average is near 3 (measured 4.1,
  // 22 of 28 inside: slightly optimistic, see docs/slam/submaps.md).
  EXPECT_GE(inside, static_cast<int>(0.75 * static_cast<double>(sum.size())));
  EXPECT_GT(mean, lo);
  EXPECT_LT(mean, hi);
}
}  // namespace
}  // namespace auvkit::submap
