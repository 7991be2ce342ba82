// The Rauch-Tung-Striebel smoother of EkfSubmap (docs/slam/submaps.md#smoothing): exact against batch least
// squares on a linear-Gaussian submap, and better than the filter on the synthetic survey of sim_world.h.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "core/error.h"
#include "submap/ekf_submap.h"
#include "submap/submap_slam.h"
#include "submap/tests/sim_world.h"

namespace auvkit::submap {
namespace {

// A submap made linear by construction: roll, pitch, yaw and the heading increments are 0 and the heading
// random walk is 0, so yaw stays exactly 0 with zero variance and every model is linear in the rest:
//   t_k+1 = t_k + v dt + w,  w ~ N(0, sigma^2 dt^2 I)   (DVL noise, white per sample)
//   z = L_j - t_k + n,       n ~ N(0, R)                 (sighting, body = base axes)
//   depth_k - depth_0 = t_z,k + e
// The smoothed mean of such a problem is the batch least-squares solution and its covariance the inverse
// of the batch information matrix, computed here independently of the filter.
TEST(EkfSubmapSmoother, EqualsBatchLeastSquaresOnALinearGaussianSubmap) {
  constexpr int kSteps = 12;
  constexpr double kDt = 1.0, kSigmaV = 0.05, kSigmaZ = 0.1, kSigmaDepth = 0.05;
  const Eigen::Vector3d v(1.0, 0.2, 0.0);
  const std::vector<Eigen::Vector3d> landmarks = {{2, 10, 5}, {6, -10, 5}, {9, 12, 6}};
  // Which landmarks each step sees; step 1 sees a clutter point (-1), seen once and timed out.
  const std::vector<std::vector<int>> seen = {{}, {-1},   {0}, {1}, {0}, {2}, {},
                                              {}, {1, 2}, {2}, {0}, {1}, {}};
  const Eigen::Vector3d clutter(3, 40, 5);

  EkfSubmapOptions o;
  o.heading_random_walk_rad_per_sqrt_s = 0.0;
  o.min_observations = 2;
  // The clutter (1 s) is dropped at the first ping past 6.5 s (step 8, after its update); the landmarks'
  // second sightings come within 5 s of their first.
  o.tentative_timeout_s = 5.5;
  o.max_landmarks = 100;
  EkfSubmap sub(0, 0.0, o);
  sub.record_pose(0.0, 0.0);

  std::mt19937_64 rng(7);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto noise = [&](double s) { return Eigen::Vector3d(s * gauss(rng), s * gauss(rng), s * gauss(rng)); };
  Eigen::Vector3d t_true = Eigen::Vector3d::Zero();
  // Measurements as the batch sees them.
  struct Obs {
    int step, landmark;
    Eigen::Vector3d z;
  };
  std::vector<Obs> observations;
  std::vector<double> depth_z(kSteps + 1, 0.0);
  std::vector<Eigen::Vector3d> v_meas(kSteps + 1);
  const Eigen::Matrix3d R = kSigmaZ * kSigmaZ * Eigen::Matrix3d::Identity();
  for (int k = 1; k <= kSteps; ++k) {
    t_true += v * kDt + noise(0.03);
    v_meas[k] = v + noise(kSigmaV);
    const auto stamp = static_cast<std::uint64_t>(k * kDt * 1e9);
    sub.predict(stamp, v_meas[k], kSigmaV, 0.0, 0.0, 0.0);
    depth_z[k] = t_true.z() + kSigmaDepth * gauss(rng);
    sub.update_depth(depth_z[k], kSigmaDepth);
    sub.record_pose(0.0, 0.0);
    std::vector<posegraph::LandmarkSighting> batch;
    for (int j : seen[k]) {
      posegraph::LandmarkSighting s;
      s.stamp_ns = stamp;
      s.p_body_m = (j >= 0 ? landmarks[j] : clutter) - t_true + noise(kSigmaZ);
      s.covariance = R;
      batch.push_back(s);
      if (j >= 0) observations.push_back({k, j, s.p_body_m});
    }
    const ObserveStats stats = sub.observe(batch, 0.0, 0.0);
    // Association is by construction: a landmark seen before is re-associated, a new one is added.
    std::size_t seen_before = 0;
    for (int j : seen[k]) {
      for (int i = 1; i < k; ++i) {
        if (std::find(seen[i].begin(), seen[i].end(), j) != seen[i].end()) {
          ++seen_before;
          break;
        }
      }
    }
    ASSERT_EQ(stats.associated, seen_before) << "step " << k;
  }
  ASSERT_EQ(sub.landmark_count(), 3u);  // the clutter was dropped mid-run

  // Batch: unknowns t_1..t_K (t_0 = 0 exactly, as the submap's base) then L_0..L_2, 3 each.
  const int n = 3 * kSteps + 3 * static_cast<int>(landmarks.size());
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(n, n);  // information
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n);
  auto t_index = [](int k) { return 3 * (k - 1); };  // k >= 1
  auto l_index = [&](int j) { return 3 * kSteps + 3 * j; };
  // Adds the factor  sum_i J_i x_i = r  with information W.
  auto add = [&](const std::vector<std::pair<int, Eigen::Matrix3d>>& blocks, const Eigen::Vector3d& r,
                 const Eigen::Matrix3d& W) {
    for (const auto& [i, Ji] : blocks) {
      b.segment<3>(i) += Ji.transpose() * W * r;
      for (const auto& [j, Jj] : blocks) A.block<3, 3>(i, j) += Ji.transpose() * W * Jj;
    }
  };
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  const Eigen::Matrix3d W_odo = I / (kSigmaV * kSigmaV * kDt * kDt);
  for (int k = 1; k <= kSteps; ++k) {
    if (k == 1) {
      add({{t_index(1), I}}, v_meas[1] * kDt, W_odo);
    } else {
      add({{t_index(k), I}, {t_index(k - 1), -I}}, v_meas[k] * kDt, W_odo);
    }
    Eigen::Matrix3d W_depth = Eigen::Matrix3d::Zero();
    W_depth(2, 2) = 1.0 / (kSigmaDepth * kSigmaDepth);
    add({{t_index(k), I}}, Eigen::Vector3d(0, 0, depth_z[k]), W_depth);
  }
  for (const Obs& ob : observations)
    add({{l_index(ob.landmark), I}, {t_index(ob.step), -I}}, ob.z, R.inverse());
  const Eigen::LDLT<Eigen::MatrixXd> batch(A);
  const Eigen::VectorXd x_batch = batch.solve(b);
  const Eigen::MatrixXd cov_batch = batch.solve(Eigen::MatrixXd::Identity(n, n));

  const std::vector<SubmapPose> smoothed = sub.smoothed_history();
  const std::vector<SubmapPose>& filtered = sub.history();
  ASSERT_EQ(smoothed.size(), static_cast<std::size_t>(kSteps + 1));
  EXPECT_LT(smoothed[0].x_base.norm(), 1e-12);  // the base: fixed at the origin
  double filtered_max_m = 0.0;
  for (int k = 1; k <= kSteps; ++k) {
    const Eigen::Vector3d expect = x_batch.segment<3>(t_index(k));
    EXPECT_LT((smoothed[k].x_base.head<3>() - expect).norm(), 1e-7) << "step " << k;
    EXPECT_NEAR(smoothed[k].x_base(3), 0.0, 1e-12);
    EXPECT_LT((smoothed[k].covariance.topLeftCorner<3, 3>() - cov_batch.block<3, 3>(t_index(k), t_index(k)))
                  .cwiseAbs()
                  .maxCoeff(),
              1e-8)
        << "step " << k;
    filtered_max_m = std::max(filtered_max_m, (filtered[k].x_base.head<3>() - expect).norm());
  }
  // The filter's poses before the last re-observations differ from the batch answer (so the check above
  // is not met by returning the filtered poses).
  EXPECT_GT(filtered_max_m, 1e-2);
  // The landmarks' final estimates are the batch's too (the filter's final state is smoothed).
  for (std::size_t j = 0; j < landmarks.size(); ++j) {
    EXPECT_LT((sub.state().segment<3>(4 + 3 * static_cast<Eigen::Index>(j)) -
               x_batch.segment<3>(l_index(static_cast<int>(j))))
                  .norm(),
              1e-7);
  }
}

TEST(EkfSubmapSmoother, NeedsTheLog) {
  EkfSubmapOptions o;
  o.smooth = false;
  EkfSubmap sub(0, 0.0, o);
  sub.record_pose(0.0, 0.0);
  EXPECT_THROW(sub.smoothed_history(), core::UsageError);
}

SubmapSlamOptions survey_options() {
  SubmapSlamOptions o;
  o.ekf.heading_random_walk_rad_per_sqrt_s = 2e-3;
  o.ekf.max_landmarks = 15;
  o.ekf.max_position_sigma_m = 2.0;
  return o;
}

// On the survey of sim_world.h (truth by construction), smoothing each submap from the global map's
// final estimate of it lowers the ATE well below the filtered trajectory's once loops are fused. Without
// loop fusion a submap's landmarks are re-seen only on consecutive pings and smoothing changes little
// (measured 0.85 -> 0.81, 1.61 -> 1.62, 0.81 -> 0.76 m: docs/slam/submaps.md).
TEST(SubmapSlamSmoothing, LowersTheAteBelowTheFilteredTrajectory) {
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    testsim::SimConfig c;
    c.seed = seed;
    c.waypoints = testsim::lawnmower_with_revisit();
    c.heading_drift_rad_per_s = geo::deg_to_rad(0.01);
    const testsim::SimRun run = testsim::simulate(c);
    SubmapSlamOptions o = survey_options();
    const SubmapSlamResult r = run_submap_slam(run.inputs, run.sightings, o);
    ASSERT_EQ(r.trajectory.size(), run.truth.size());
    ASSERT_EQ(r.filtered_trajectory.size(), run.truth.size());
    const double smoothed = testsim::ate_m(r.trajectory, run.truth);
    const double filtered = testsim::ate_m(r.filtered_trajectory, run.truth);
    o.smooth_from_map = false;
    const double local_only =
        testsim::ate_m(run_submap_slam(run.inputs, run.sightings, o).trajectory, run.truth);
    o.ekf.smooth = false;
    const SubmapSlamResult r_off = run_submap_slam(run.inputs, run.sightings, o);
    // Smoothing leaves the filter alone: the filtered trajectory is the one without smoothing.
    ASSERT_EQ(r_off.trajectory.size(), r.filtered_trajectory.size());
    for (std::size_t i = 0; i < r_off.trajectory.size(); i += 50) {
      EXPECT_LT((r_off.trajectory[i].second.p_m - r.filtered_trajectory[i].second.p_m).norm(), 1e-9);
    }
    std::printf(
        "seed %d: ATE smoothed from the map %.3f m, smoothed in the submap only %.3f m, filtered %.3f m\n",
        static_cast<int>(seed), smoothed, local_only, filtered);
    // Measured 0.26, 0.33, 0.28 m against 0.44, 0.46, 0.50 m filtered.
    EXPECT_LT(smoothed, 0.8 * filtered) << "seed " << seed;
    EXPECT_LT(smoothed, local_only) << "seed " << seed;
  }
}

}  // namespace
}  // namespace auvkit::submap
