// Camera loop closures on the simulated hull inspection (data-samples/scenarios/hull_inspection.json):
// auv-sim renders the hull camera, the navigation graph is solved, add_camera_constraints pairs keyframes by
// predicted image overlap and registers them (lib/vision), and the solve with the constraints is scored
// against the simulator's /truth/pose beside the navigation-only solve (docs/slam/missions.md).
#include "tools/mission_frontends.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <iterator>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "core/error.h"
#include "core/io.h"
#include "core/summary.h"
#include "eval/trajectory.h"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/RawImage.pb.h"
#include "log/writer.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "posegraph/mission_graph.h"
#include "slam/solver.h"
#include "testing/testing.h"
#include "tools/auv_eval.h"
#include "tools/mission_inputs.h"

namespace auvkit::tools {
namespace {

std::string tool(const std::string& name) { return testing::shell_quote(testing::tool_path(name)); }

// The hull scenario without the sensors a test does not read, written to dir.
std::filesystem::path hull_scenario(const testing::TempDir& dir, const std::set<std::string>& dropped) {
  std::ifstream file(testing::source_dir() / "data-samples/scenarios/hull_inspection.json");
  auto j = nlohmann::json::parse(file, nullptr, true, /*ignore_comments=*/true);
  nlohmann::json sensors = nlohmann::json::array();
  for (const auto& s : j["sensors"])
    if (!dropped.contains(s["type"].get<std::string>())) sensors.push_back(s);
  j["sensors"] = sensors;
  const auto path = dir / "hull.json";
  std::ofstream(path) << j.dump(2);
  return path;
}

eval::Trajectory keyframes_of(const posegraph::PoseGraph& graph) {
  eval::Trajectory t;
  for (const auto& v : graph.poses()) t.push_back({*v.stamp_ns, v.T_world_body});
  return t;
}

// Keyframes where the DVL had lock on the hull (the nearest sample within 1 s valid): the strips, where
// the camera sees the hull; the rest are the transits round the hull's ends.
std::set<posegraph::Key> keyframes_on_the_hull(const posegraph::PoseGraph& graph,
                                               const posegraph::MissionInputs& inputs) {
  std::set<posegraph::Key> on;
  for (const auto& v : graph.poses()) {
    const auto it =
        std::lower_bound(inputs.dvl.begin(), inputs.dvl.end(), *v.stamp_ns,
                         [](const posegraph::DvlSample& d, std::uint64_t t) { return d.stamp_ns < t; });
    for (auto c : {it, it == inputs.dvl.begin() ? it : std::prev(it)}) {
      if (c == inputs.dvl.end()) continue;
      const double dt = std::abs(static_cast<double>(c->stamp_ns) - static_cast<double>(*v.stamp_ns)) * 1e-9;
      if (dt < 1.0 && c->valid) on.insert(v.id);
    }
  }
  return on;
}

eval::Trajectory subset(const posegraph::PoseGraph& graph, const std::set<posegraph::Key>& keys) {
  eval::Trajectory t;
  for (const auto& v : graph.poses())
    if (keys.contains(v.id)) t.push_back({*v.stamp_ns, v.T_world_body});
  return t;
}

// The revisit error: for each pair of keyframes a camera constraint joins (two strips seeing the same
// patch of hull), the error of the estimated relative position against the true one, metres.
std::vector<double> revisit_errors(const std::vector<posegraph::CameraFactor>& pairs,
                                   const std::map<posegraph::Key, geo::Pose3>& estimate,
                                   const std::map<posegraph::Key, geo::Pose3>& truth) {
  std::vector<double> e;
  for (const auto& f : pairs) {
    const auto rel_est = geo::relative(estimate.at(f.from), estimate.at(f.to));
    const auto rel_true = geo::relative(truth.at(f.from), truth.at(f.to));
    e.push_back((rel_est.p_m - rel_true.p_m).norm());
  }
  std::sort(e.begin(), e.end());
  return e;
}

std::map<posegraph::Key, geo::Pose3> poses_of(const posegraph::PoseGraph& graph) {
  std::map<posegraph::Key, geo::Pose3> m;
  for (const auto& v : graph.poses()) m[v.id] = v.T_world_body;
  return m;
}

TEST(CameraFrontendOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(CameraFrontendOptions{}.check(), std::nullopt);
  CameraFrontendOptions o;
  o.candidates_per_keyframe = 0;
  EXPECT_EQ(o.check().value_or(""), "camera.candidates_per_keyframe = 0, must be >= 1");
  o = {};
  o.prior_sigma_floor_m = -0.5;
  EXPECT_EQ(o.check().value_or(""), "camera.prior_sigma_floor_m = -0.5, must be > 0");
  o = {};
  o.topics = "[";
  EXPECT_NE(o.check().value_or("").find("not a regular expression"), std::string::npos);
}

// The hull's transits round its ends have no bottom lock: the IMU bridges them (MissionGraphOptions::
// imu_gap_bridge) where interpolating between the velocities either side cannot follow the turn.
TEST(MissionGraph, HullInspectionImuBridgesTheDvlGaps) {
  testing::TempDir dir;
  const std::filesystem::path auv = dir / "hull.auv";
  const auto r =
      testing::run_command(tool("auv-sim") + " " +
                           testing::shell_quote(hull_scenario(dir, {"fls", "profiler", "camera"}).string()) +
                           " -q -o " + testing::shell_quote(auv.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto inputs = read_mission_inputs(auv.string());
  ASSERT_FALSE(inputs.imu.empty());
  core::RunSummary read_summary("test");
  const eval::Trajectory truth = read_trajectory(auv.string(), "/truth/pose", read_summary);
  eval::TrajectoryEvalOptions eo;
  eo.alignment = eval::Alignment::kFourDof;
  auto solve = [&](bool bridge) {
    posegraph::MissionGraphOptions mo;
    mo.keyframe_max_interval_s = 4.0;
    mo.imu_gap_bridge = bridge;
    auto mg = posegraph::build_mission_graph(inputs, mo);
    eval::Trajectory dr;
    for (const auto& [t, T] : mg.dead_reckoning) dr.push_back({t, T});
    const auto dr_ate = eval::evaluate_trajectory(dr, truth, eo).ate;
    EXPECT_TRUE(slam::optimize(mg.graph).converged);
    const auto ate = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, eo).ate;
    std::cout << (bridge ? "IMU bridge:    " : "interpolation: ") << mg.dvl_gaps << " gaps, "
              << mg.dvl_gaps_bridged_by_imu << " bridged; dead reckoning ATE " << dr_ate.translation_m.rmse
              << " m (max " << dr_ate.translation_m.max << "), solved " << ate.translation_m.rmse
              << " m (max " << ate.translation_m.max << ")\n";
    return std::pair{mg, ate};
  };
  const auto [interpolated, ate_interpolated] = solve(false);
  const auto [bridged, ate_bridged] = solve(true);
  EXPECT_EQ(interpolated.dvl_gaps_bridged_by_imu, 0u);
  EXPECT_GT(bridged.dvl_gaps, 0u);
  EXPECT_EQ(bridged.dvl_gaps_bridged_by_imu, bridged.dvl_gaps);
  EXPECT_LT(ate_bridged.translation_m.rmse, 0.7 * ate_interpolated.translation_m.rmse);
}

TEST(CameraFrontend, HullInspectionCameraConstraintsAgreeWithTheTruth) {
  testing::TempDir dir;
  std::filesystem::path auv = dir / "hull.auv";
  const auto r = testing::run_command(tool("auv-sim") + " " +
                                      testing::shell_quote(hull_scenario(dir, {"fls", "profiler"}).string()) +
                                      " -q -o " + testing::shell_quote(auv.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  posegraph::MissionGraphOptions mo;
  mo.keyframe_max_interval_s = 4.0;  // about 1.2 m along a strip at 0.3 m/s: consecutive images overlap
  const auto inputs = read_mission_inputs(auv.string());
  auto mg = posegraph::build_mission_graph(inputs, mo);
  auto nav = slam::optimize(mg.graph);
  ASSERT_TRUE(nav.converged) << nav.termination;
  core::RunSummary read_summary("test");
  const eval::Trajectory truth = read_trajectory(auv.string(), "/truth/pose", read_summary);
  // Without absolute fixes the start position and the heading are a gauge nothing observes (the AHRS's
  // constant heading bias turns the whole track): the ATE is taken after a 4-DOF alignment (yaw and
  // translation, docs/metrics.md). The unaligned figure is printed beside it.
  eval::TrajectoryEvalOptions eo, unaligned;
  eo.alignment = eval::Alignment::kFourDof;
  unaligned.alignment = eval::Alignment::kNone;
  const auto ate_nav = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, eo).ate;
  const auto ate_nav_unaligned = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, unaligned).ate;
  const auto on_hull = keyframes_on_the_hull(mg.graph, inputs);
  const auto ate_nav_hull = eval::evaluate_trajectory(subset(mg.graph, on_hull), truth, eo).ate;
  const auto nav_pose = poses_of(mg.graph);

  // Rounds as slam-batch mission runs them: register at the current solution, solve, again.
  FrontendReport report;
  KeyPairs tried;
  for (int round = 0; round < 3; ++round) {
    const FrontendReport r = add_camera_constraints(auv.string(), mg.graph, CameraFrontendOptions{}, &tried);
    report += r;
    std::cout << "round " << round << ": " << r.camera_candidates << " candidates, " << r.camera_accepted
              << " accepted\n";
    if (r.camera_accepted == 0) break;
    const auto solved = slam::optimize(mg.graph);
    ASSERT_TRUE(solved.converged) << solved.termination;
    if (const auto removed = remove_inconsistent_camera_constraints(mg.graph)) {
      std::cout << "  removed " << removed << " inconsistent with the solution\n";
      report.camera_accepted -= removed;
      report.camera_rejections["inconsistent_with_solution"] += removed;
      ASSERT_TRUE(slam::optimize(mg.graph).converged);
    }
  }
  // Every accepted constraint against the truth: its 5-DOF measurement minus the true relative pose's,
  // as chi-square with the constraint's own information (5 dof: median 4.35 when the covariance is right).
  std::map<posegraph::Key, geo::Pose3> true_pose;
  {
    const auto pairs = eval::associate(keyframes_of(mg.graph), truth, {}).pairs;
    for (const auto& v : mg.graph.poses())
      for (const auto& pr : pairs)
        if (pr.stamp_ns == *v.stamp_ns) true_pose[v.id] = pr.truth;
  }
  std::vector<double> truth_chi2;
  double worst_direction_deg = 0.0;
  for (const auto& f : mg.graph.camera_constraints) {
    if (!true_pose.contains(f.from) || !true_pose.contains(f.to)) continue;
    const auto t = vision::five_dof_of(geo::relative(true_pose[f.from], true_pose[f.to]));
    Eigen::Matrix<double, 5, 1> r;
    r(0) = std::remainder(f.azimuth_rad - t.azimuth_rad, 2 * M_PI);
    r(1) = f.elevation_rad - t.elevation_rad;
    const Eigen::AngleAxisd d(t.q_from_to.conjugate() * f.q_from_to);
    r.tail<3>() = d.angle() * d.axis();
    truth_chi2.push_back(r.dot(f.information * r));
    worst_direction_deg = std::max(worst_direction_deg, r.head<2>().norm() * 180 / M_PI);
  }
  std::sort(truth_chi2.begin(), truth_chi2.end());
  if (!truth_chi2.empty())
    std::cout << "camera constraints against the truth: chi2 median " << truth_chi2[truth_chi2.size() / 2]
              << ", max " << truth_chi2.back() << ", worst baseline direction error " << worst_direction_deg
              << " deg\n";

  const auto ate_cam = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, eo).ate;
  const auto ate_cam_unaligned = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, unaligned).ate;
  const auto ate_cam_hull = eval::evaluate_trajectory(subset(mg.graph, on_hull), truth, eo).ate;
  const auto revisit_nav = revisit_errors(mg.graph.camera_constraints, nav_pose, true_pose);
  const auto revisit_cam = revisit_errors(mg.graph.camera_constraints, poses_of(mg.graph), true_pose);
  std::cout << "keyframes " << mg.keyframes << ", camera frames " << report.camera_frames << ", candidates "
            << report.camera_candidates << ", accepted " << report.camera_accepted << " ("
            << report.camera_seconds << " s)\n";
  for (const auto& [why, n] : report.camera_rejections)
    std::cout << "  rejected " << why << ": " << n << "\n";
  std::cout << "ATE navigation only: rmse " << ate_nav.translation_m.rmse << " m, max "
            << ate_nav.translation_m.max << " m\nATE with camera:     rmse " << ate_cam.translation_m.rmse
            << " m, max " << ate_cam.translation_m.max << " m\n(unaligned: navigation only "
            << ate_nav_unaligned.translation_m.rmse << " m, with camera "
            << ate_cam_unaligned.translation_m.rmse << " m)\n"
            << "ATE on the hull (" << on_hull.size() << " of " << mg.keyframes
            << " keyframes with DVL lock): "
            << "navigation " << ate_nav_hull.translation_m.rmse << " m, with camera "
            << ate_cam_hull.translation_m.rmse << " m\n";
  if (!revisit_cam.empty())
    std::cout << "revisit error (relative position of the keyframes a camera constraint joins): navigation "
              << "median " << revisit_nav[revisit_nav.size() / 2] << " m, max " << revisit_nav.back()
              << " m; with camera median " << revisit_cam[revisit_cam.size() / 2] << " m, max "
              << revisit_cam.back() << " m\n";
  // Measured (docs/slam/missions.md), with the IMU bridging the DVL gaps: 80 of 601 pairs accepted, one
  // removed as inconsistent with the solution (9 sigma off in elevation); against the truth the other 79
  // have chi2 median 1.14, max 7.40, worst baseline direction 1.44 deg: right, and their covariance still
  // conservative (a right one gives a median of 4.35). The revisit error falls from a median of 0.065 m
  // (max 0.105) to 0.009 m (max 0.050): the strips come back onto each other within centimetres. The ATE
  // stays at the navigation's, 0.098 -> 0.110 m: the camera joins strips of one side, and the two sides
  // are joined only through the transits round the hull's ends.
  EXPECT_GT(report.camera_accepted, 40u);
  ASSERT_EQ(truth_chi2.size(), mg.graph.camera_constraints.size());
  EXPECT_LT(truth_chi2.back(), 20.5);  // chi-square 5 dof at 99.9 %: no wrong constraint accepted
  EXPECT_LT(worst_direction_deg, 5.0);
  ASSERT_FALSE(revisit_cam.empty());
  EXPECT_LT(revisit_cam[revisit_cam.size() / 2], 0.03);
  EXPECT_LT(revisit_cam[revisit_cam.size() / 2], 0.3 * revisit_nav[revisit_nav.size() / 2]);
  EXPECT_LT(revisit_cam.back(), 0.1);
  EXPECT_LT(ate_cam.translation_m.rmse, 1.15 * ate_nav.translation_m.rmse);
  EXPECT_LT(ate_cam.translation_m.rmse, 1.5);
}

// A camera stream the front end cannot use is an error naming the file and what is missing, not a silent
// skip: images without their calibration, then a calibration without the camera's mounting record.
TEST(CameraFrontend, MissingCalibrationOrMountingIsAnInputErrorNamingTheFile) {
  constexpr std::uint64_t kT0 = 1'780'000'000'000'000'000ull;
  posegraph::PoseGraph graph;
  for (int i = 0; i < 2; ++i) {
    posegraph::PoseVertex v;
    v.id = static_cast<posegraph::Key>(i);
    v.stamp_ns = kT0 + static_cast<std::uint64_t>(i) * 60'000'000'000ull;
    v.T_world_body.p_m = Eigen::Vector3d(0.5 * i, 0, 0);
    graph.add_pose(v);
  }
  testing::TempDir dir;
  auto write = [&](const std::string& name, bool calibration, bool mounting) {
    const std::string path = (dir / name).string();
    auto sink = core::open_file_sink(path);
    log::McapWriter mcap(*sink);
    msg::ProtoWriter writer(mcap);
    if (mounting) {
      msg::SensorMounting m;
      m.sensor = "cam";
      mcap.write_metadata(m.record_name(), m.to_metadata());
    }
    for (const auto& v : graph.poses()) {
      foxglove::RawImage image;
      image.mutable_timestamp()->set_seconds(static_cast<std::int64_t>(*v.stamp_ns / 1'000'000'000ull));
      image.mutable_timestamp()->set_nanos(static_cast<std::int32_t>(*v.stamp_ns % 1'000'000'000ull));
      image.set_frame_id("cam");
      image.set_width(4);
      image.set_height(4);
      image.set_encoding("mono8");
      image.set_step(4);
      image.set_data(std::string(16, '\x40'));
      writer.write("/camera/cam/raw", *v.stamp_ns, image);
      if (calibration) {
        foxglove::CameraCalibration c;
        *c.mutable_timestamp() = image.timestamp();
        c.set_frame_id("cam");
        c.set_width(4);
        c.set_height(4);
        for (double k : {3.0, 0.0, 1.5, 0.0, 3.0, 1.5, 0.0, 0.0, 1.0}) c.add_k(k);
        writer.write("/camera/cam/calibration", *v.stamp_ns, c);
      }
    }
    mcap.close();
    sink->commit();
    return path;
  };
  auto error_of = [&](const std::string& path) -> std::string {
    try {
      add_camera_constraints(path, graph, CameraFrontendOptions{});
    } catch (const core::InputError& e) {
      return e.what();
    }
    return "no exception";
  };
  const std::string no_calibration = error_of(write("no_calibration.auv", false, true));
  EXPECT_NE(no_calibration.find("no_calibration.auv"), std::string::npos) << no_calibration;
  EXPECT_NE(no_calibration.find("/camera/cam/calibration"), std::string::npos) << no_calibration;
  const std::string no_mounting = error_of(write("no_mounting.auv", true, false));
  EXPECT_NE(no_mounting.find("no_mounting.auv"), std::string::npos) << no_mounting;
  EXPECT_NE(no_mounting.find("auvkit.mounting.cam"), std::string::npos) << no_mounting;
  EXPECT_TRUE(graph.camera_constraints.empty());
}

}  // namespace
}  // namespace auvkit::tools
