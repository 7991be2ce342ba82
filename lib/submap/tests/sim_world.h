// A small deterministic side-scan survey for the submap tests: point landmarks on a flat seabed, a
// vehicle flying waypoint legs at constant depth, a DVL with white noise, an AHRS whose heading error
// drifts (a constant rate plus a random walk), and sightings of the landmarks inside a side-scan-like
// swath (a few metres along track, min..max range to either side) with Gaussian noise of exactly the
// stated covariance, plus random clutter. The truth is integrated with the same discretisation the EKF
// uses (velocity rotated by the mid-interval heading), so a noise-free run reproduces the truth.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <random>
#include <utility>
#include <vector>

#include "geo/pose.h"
#include "geo/rotation.h"
#include "posegraph/mission_graph.h"
#include "posegraph/sighting.h"

namespace auvkit::submap::testsim {

struct SimConfig {
  std::uint64_t seed = 1;
  std::vector<Eigen::Vector2d> waypoints;  // x north, y east, metres; the vehicle starts at the first
  double speed_mps = 1.5;
  double dvl_period_s = 0.5;
  int ping_every = 2;  // sightings at every 2nd DVL stamp (1 Hz)
  double dvl_sigma_mps = 0.02;
  double heading_drift_rad_per_s = 0.0;      // AHRS heading error rate
  double heading_walk_rad_per_sqrt_s = 0.0;  // AHRS heading error random walk
  double vehicle_depth_m = 20.0;
  double depth_sigma_m = 0.05;
  double seabed_depth_m = 30.0;
  double along_track_half_m = 2.0;
  double swath_min_m = 5.0;
  double swath_max_m = 35.0;
  Eigen::Vector3d sighting_sigma_m{0.3, 0.2, 0.5};  // body x (along track), y (across), z
  double clutter_per_ping = 0.3;                    // expected clutter sightings per ping
  // Landmark field: count, area, minimum separation.
  int landmarks = 60;
  Eigen::Vector2d area_min{-10.0, -35.0};
  Eigen::Vector2d area_max{130.0, 125.0};
  double min_separation_m = 5.0;
};

struct SimRun {
  posegraph::MissionInputs inputs;
  std::vector<posegraph::LandmarkSighting> sightings;
  std::vector<int> sighting_landmark;  // true landmark index of each sighting, -1 for clutter
  std::vector<std::pair<std::uint64_t, geo::Pose3>> truth;  // T_world_body at every DVL stamp
  std::vector<Eigen::Vector3d> landmarks_world;
};

// The boustrophedon of the tests: four 120 m legs 30 m apart, then back west and a fifth leg along
// y = 10 m that revisits the first leg's swath.
inline std::vector<Eigen::Vector2d> lawnmower_with_revisit() {
  return {{0, 0}, {120, 0}, {120, 30}, {0, 30}, {0, 60}, {120, 60}, {120, 90}, {0, 90}, {0, 10}, {120, 10}};
}
// The same legs without the revisit (no loop closure possible beyond consecutive overlap).
inline std::vector<Eigen::Vector2d> lawnmower_no_revisit() {
  return {{0, 0}, {120, 0}, {120, 30}, {0, 30}, {0, 60}, {120, 60}};
}

inline SimRun simulate(const SimConfig& c) {
  std::mt19937_64 rng(c.seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  SimRun run;

  // Landmarks by rejection sampling (same field for every seed of the noise: seeded separately).
  std::mt19937_64 field_rng(12345);
  while (static_cast<int>(run.landmarks_world.size()) < c.landmarks) {
    const Eigen::Vector2d xy = c.area_min.array() + (c.area_max - c.area_min).array() *
                                                        Eigen::Array2d(uni(field_rng), uni(field_rng));
    bool ok = true;
    for (const auto& l : run.landmarks_world) ok = ok && (l.head<2>() - xy).norm() >= c.min_separation_m;
    if (ok) run.landmarks_world.emplace_back(xy.x(), xy.y(), c.seabed_depth_m);
  }

  // Heading along the path as a function of distance travelled.
  std::vector<double> seg_len, seg_heading;
  double total = 0.0;
  for (std::size_t i = 0; i + 1 < c.waypoints.size(); ++i) {
    const Eigen::Vector2d d = c.waypoints[i + 1] - c.waypoints[i];
    seg_len.push_back(d.norm());
    seg_heading.push_back(std::atan2(d.y(), d.x()));
    total += d.norm();
  }
  auto heading_at = [&](double s) {
    for (std::size_t i = 0; i < seg_len.size(); ++i) {
      if (s < seg_len[i]) return seg_heading[i];
      s -= seg_len[i];
    }
    return seg_heading.back();
  };

  const std::uint64_t t0 = 1'000'000'000ULL;
  const auto period_ns = static_cast<std::uint64_t>(c.dvl_period_s * 1e9);
  const int steps = static_cast<int>(total / (c.speed_mps * c.dvl_period_s));
  Eigen::Vector3d p(c.waypoints[0].x(), c.waypoints[0].y(), c.vehicle_depth_m);
  double yaw = heading_at(0.0);
  double heading_error = 0.0;
  const Eigen::Vector3d v_body(c.speed_mps, 0.0, 0.0);
  const Eigen::Matrix3d C = c.sighting_sigma_m.cwiseAbs2().asDiagonal();
  const std::poisson_distribution<int> clutter_count(c.clutter_per_ping);
  std::poisson_distribution<int> clutter = clutter_count;

  for (int k = 0; k <= steps; ++k) {
    const std::uint64_t t = t0 + static_cast<std::uint64_t>(k) * period_ns;
    if (k > 0) {
      const double yaw_new = heading_at(c.speed_mps * c.dvl_period_s * k);
      const double yaw_mid = yaw + 0.5 * geo::angle_diff(yaw_new, yaw);
      p += geo::from_roll_pitch_yaw(0, 0, yaw_mid) * v_body * c.dvl_period_s;
      yaw = yaw_new;
      heading_error += c.heading_drift_rad_per_s * c.dvl_period_s +
                       c.heading_walk_rad_per_sqrt_s * std::sqrt(c.dvl_period_s) * gauss(rng);
      posegraph::DvlSample d;
      d.stamp_ns = t;
      d.v_body_mps = v_body + c.dvl_sigma_mps * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
      d.valid = true;
      d.sigma_mps = c.dvl_sigma_mps;
      run.inputs.dvl.push_back(d);
    } else {
      posegraph::DvlSample d;  // the first sample only starts the clock
      d.stamp_ns = t;
      d.v_body_mps = v_body;
      d.valid = true;
      d.sigma_mps = c.dvl_sigma_mps;
      run.inputs.dvl.push_back(d);
    }
    posegraph::AttitudeSample a;
    a.stamp_ns = t;
    a.heading_rad = geo::wrap_pi(yaw + heading_error);
    run.inputs.attitude.push_back(a);
    posegraph::DepthSample z;
    z.stamp_ns = t;
    z.depth_m = p.z() + c.depth_sigma_m * gauss(rng);
    z.sigma_m = c.depth_sigma_m;
    run.inputs.depth.push_back(z);
    const geo::Pose3 T_world_body{geo::from_roll_pitch_yaw(0, 0, yaw), p};
    run.truth.emplace_back(t, T_world_body);

    if (k % c.ping_every != 0) continue;
    const geo::Pose3 T_body_world = T_world_body.inverse();
    auto emit = [&](const Eigen::Vector3d& p_body, int truth_index) {
      posegraph::LandmarkSighting s;
      s.stamp_ns = t;
      s.p_body_m =
          p_body + c.sighting_sigma_m.cwiseProduct(Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng)));
      s.covariance = C;
      s.source = "/detect/sss";
      run.sightings.push_back(s);
      run.sighting_landmark.push_back(truth_index);
    };
    for (std::size_t j = 0; j < run.landmarks_world.size(); ++j) {
      const Eigen::Vector3d b = T_body_world * run.landmarks_world[j];
      const double across = std::abs(b.y());
      if (std::abs(b.x()) <= c.along_track_half_m && across >= c.swath_min_m && across <= c.swath_max_m) {
        emit(b, static_cast<int>(j));
      }
    }
    for (int n = clutter(rng); n > 0; --n) {
      const double side = uni(rng) < 0.5 ? -1.0 : 1.0;
      const Eigen::Vector3d b((2.0 * uni(rng) - 1.0) * c.along_track_half_m,
                              side * (c.swath_min_m + uni(rng) * (c.swath_max_m - c.swath_min_m)),
                              c.seabed_depth_m - c.vehicle_depth_m);
      emit(b, -1);
    }
  }
  return run;
}

// Absolute trajectory error (RMS of the position differences at matching stamps; no alignment: both
// start at the same known pose), metres.
inline double ate_m(const std::vector<std::pair<std::uint64_t, geo::Pose3>>& estimate,
                    const std::vector<std::pair<std::uint64_t, geo::Pose3>>& truth) {
  double sum = 0.0;
  std::size_t n = 0, j = 0;
  for (const auto& [t, pose] : estimate) {
    while (j < truth.size() && truth[j].first < t) ++j;
    if (j < truth.size() && truth[j].first == t) {
      sum += (pose.p_m - truth[j].second.p_m).squaredNorm();
      ++n;
    }
  }
  return n ? std::sqrt(sum / static_cast<double>(n)) : 0.0;
}

}  // namespace auvkit::submap::testsim
