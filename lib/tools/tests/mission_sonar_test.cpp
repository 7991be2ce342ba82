// Sonar (NDT) loop closures in missions (docs/slam/frontends.md, "Sonar loop closures in missions"): auv-sim
// flies a rectangle one and a half times at 9 m altitude over a rocky seabed with a forward-looking sonar
// pitched down at it and a drifting AHRS heading bias; the navigation graph is solved, add_sonar_constraints
// pairs keyframes whose fans overlap and registers them, and every accepted constraint is compared with the
// simulator's /truth/pose; the solve with them is scored against the truth beside the navigation-only one.
#include "tools/mission_sonar.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "auvkit/sonar.pb.h"
#include "core/error.h"
#include "core/io.h"
#include "core/summary.h"
#include "eval/trajectory.h"
#include "geo/rotation.h"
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

// The scenario (modelled on data-samples/scenarios/fls_transit.json): a 60 x 20 m rectangle flown from the
// south-west corner north, east, south, west and north again, so the first leg's seabed is seen twice in
// the same direction about 110 s apart, and the short legs' once each way. Seabed 20 m deep, the vehicle at
// 11 m: about 9 m altitude. 400 rocks in 140 x 100 m (about 10 in each fan) on a rough sandy seabed.
// The FLS (Oculus-like, 128 beams over 90 deg, 35 m) is pitched 28 deg down: with its 20 deg aperture it
// sees the seabed from about 13 to 27 m ahead. The AHRS heading bias is a Gauss-Markov process (4 deg, 100
// s), so the dead reckoning's heading on the revisit differs from the first pass; the DVL has a 1 % scale
// error.
constexpr const char* kScenario = R"({
  "name": "fls_loop", "description": "FLS pitched down over a rocky seabed, a rectangle flown 1.5 times",
  "seed": 7, "start_time": "2026-06-01T09:00:00Z",
  "world": {
    "origin": {"latitude_deg": 43.0, "longitude_deg": 5.9},
    "seabed": {
      "extent_m": [140, 100], "origin_m": [-30, -40], "cell_m": 0.5, "depth_m": 20,
      "rocks": {"count": 400, "radius_m": [0.4, 1.2]},
      "roughness": {"amplitude_m": 0.3, "wavelength_m": 10, "octaves": 3},
      "sediment": {"type": "sand"}
    }
  },
  "vehicle": {"name": "girona500", "preset": "girona500"},
  "mission": {"type": "waypoints", "speed_mps": 1.5,
              "waypoints": [[0, 0, 11], [60, 0, 11], [60, 20, 11], [0, 20, 11], [0, 0, 11], [60, 0, 11]]},
  "sensors": [
    {"type": "ahrs", "name": "ahrs", "heading_bias_stddev_deg": 4, "heading_bias_tau_s": 100},
    {"type": "dvl", "name": "dvl", "velocity_scale_factor": 0.01, "mounting": {"lever_arm_m": [0.2, 0, 0.3]}},
    {"type": "depth", "name": "depth"},
    {"type": "fls", "name": "fls", "rate_hz": 2, "preset": "oculus_m750d", "field_of_view_deg": 90,
     "beams": 128, "max_range_m": 35, "range_resolution_m": 0.1,
     "mounting": {"lever_arm_m": [0.9, 0, 0.1], "pitch_deg": -28}}
  ]
})";

eval::Trajectory keyframes_of(const posegraph::PoseGraph& graph) {
  eval::Trajectory t;
  for (const auto& v : graph.poses()) t.push_back({*v.stamp_ns, v.T_world_body});
  return t;
}

class SonarMission : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir;
    const auto scenario = *dir_ / "fls_loop.json";
    std::ofstream(scenario) << kScenario;
    auv_ = new std::string((*dir_ / "fls_loop.auv").string());
    const auto r = testing::run_command(tool("auv-sim") + " " + testing::shell_quote(scenario.string()) +
                                        " -q -o " + testing::shell_quote(*auv_));
    sim_ok_ = r.exit_code == 0;
    if (!sim_ok_) std::cerr << r.err;
  }
  static void TearDownTestSuite() {
    delete auv_;
    delete dir_;
  }
  static inline testing::TempDir* dir_ = nullptr;
  static inline std::string* auv_ = nullptr;
  static inline bool sim_ok_ = false;
};

TEST(SonarFrontendOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(SonarFrontendOptions{}.check(), std::nullopt);
  SonarFrontendOptions o;
  o.candidates_per_keyframe = 0;
  EXPECT_EQ(o.check().value_or(""), "sonar.candidates_per_keyframe = 0, must be >= 1");
  o = {};
  o.plane = "wall";
  EXPECT_EQ(o.check().value_or(""), "sonar.plane = 'wall', must be seabed or hull");
  o = {};
  o.topics = "[";
  EXPECT_NE(o.check().value_or("").find("not a regular expression"), std::string::npos);
  o = {};
  o.ndt.cell_m = -1;
  EXPECT_NE(o.check().value_or("").find("cell_m"), std::string::npos);
}

TEST_F(SonarMission, AcceptedConstraintsAgreeWithTheTruthAndTheTrajectoryIsNoWorse) {
  ASSERT_TRUE(sim_ok_);
  auto mg = posegraph::build_mission_graph(read_mission_inputs(*auv_), posegraph::MissionGraphOptions{});
  auto nav = slam::optimize(mg.graph);
  ASSERT_TRUE(nav.converged) << nav.termination;
  core::RunSummary read_summary("test");
  const eval::Trajectory truth = read_trajectory(*auv_, "/truth/pose", read_summary);
  // Nothing observes the start position and heading (no fixes): the ATE after a 4-DOF alignment (yaw and
  // translation, docs/metrics.md).
  eval::TrajectoryEvalOptions eo;
  eo.alignment = eval::Alignment::kFourDof;
  const auto ate_nav = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, eo).ate;

  // Rounds as slam-batch mission runs them.
  SonarReport report;
  KeyPairs tried;
  for (int round = 0; round < 3; ++round) {
    const SonarReport r = add_sonar_constraints(*auv_, mg.graph, SonarFrontendOptions{}, &tried);
    report += r;
    std::cout << "round " << round << ": " << r.candidates << " candidates, " << r.accepted << " accepted\n";
    if (r.accepted == 0) break;
    const auto solved = slam::optimize(mg.graph);
    ASSERT_TRUE(solved.converged) << solved.termination;
  }
  std::cout << "keyframes " << mg.keyframes << ", sonar frames " << report.frames << " (" << report.points
            << " points on the plane, " << report.off_plane << " off it, " << report.near_edge
            << " at the near edge), candidates " << report.candidates << ", accepted " << report.accepted
            << " (" << report.seconds << " s)\n";
  for (const auto& [why, n] : report.rejections) std::cout << "  rejected " << why << ": " << n << "\n";

  // Each accepted constraint minus the true planar relative pose (same convention as the factor:
  // b's position in a's heading frame, heading change), as chi-square with the constraint's own
  // information (3 dof: 99.9 % below 16.27 when the information is right).
  std::map<posegraph::Key, geo::Pose3> true_pose;
  {
    const auto pairs = eval::associate(keyframes_of(mg.graph), truth, {}).pairs;
    for (const auto& v : mg.graph.poses())
      for (const auto& pr : pairs)
        if (pr.stamp_ns == *v.stamp_ns) true_pose[v.id] = pr.truth;
  }
  std::vector<double> truth_chi2;
  for (const auto& f : mg.graph.planar_constraints) {
    if (!true_pose.contains(f.from) || !true_pose.contains(f.to)) continue;
    const geo::Pose3& a = true_pose[f.from];
    const geo::Pose3& b = true_pose[f.to];
    const double ya = geo::roll_pitch_yaw(a.q).yaw_rad, yb = geo::roll_pitch_yaw(b.q).yaw_rad;
    const Eigen::Vector2d d = (b.p_m - a.p_m).head<2>();
    const Eigen::Vector3d t(std::cos(ya) * d.x() + std::sin(ya) * d.y(),
                            -std::sin(ya) * d.x() + std::cos(ya) * d.y(), geo::wrap_pi(yb - ya));
    const Eigen::Vector3d r(f.dx_m - t.x(), f.dy_m - t.y(), geo::wrap_pi(f.dyaw_rad - t.z()));
    truth_chi2.push_back(r.dot(f.information * r));
  }
  std::sort(truth_chi2.begin(), truth_chi2.end());
  if (!truth_chi2.empty())
    std::cout << "sonar constraints against the truth: chi2 median " << truth_chi2[truth_chi2.size() / 2]
              << ", max " << truth_chi2.back() << "\n";
  const auto ate_sonar = eval::evaluate_trajectory(keyframes_of(mg.graph), truth, eo).ate;
  std::cout << "ATE (4-DOF aligned) navigation only: rmse " << ate_nav.translation_m.rmse << " m, max "
            << ate_nav.translation_m.max << " m\nATE with sonar:                     rmse "
            << ate_sonar.translation_m.rmse << " m, max " << ate_sonar.translation_m.max << " m\n";

  // Measured (docs/slam/frontends.md): 5 of 60 pairs accepted, chi2 against the truth median 1.25, max
  // 6.03; ATE 2.20 -> 0.41 m. The gain is asserted with a wide margin (half the navigation's ATE).
  EXPECT_GE(report.accepted, 3u);
  ASSERT_EQ(truth_chi2.size(), mg.graph.planar_constraints.size());
  EXPECT_LT(truth_chi2.back(), 16.27);  // chi-square 3 dof at 99.9 %: no wrong constraint accepted
  EXPECT_LT(ate_sonar.translation_m.rmse, 0.5 * ate_nav.translation_m.rmse);
}

// The tool's wiring: slam-batch mission reports the sonar front end, and --sonar off adds nothing.
TEST_F(SonarMission, SlamBatchMissionReportsSonarConstraintsAndOffTurnsThemOff) {
  ASSERT_TRUE(sim_ok_);
  auto run = [&](const std::string& extra) {
    const auto out = *dir_ / "out.auv";
    const auto r = testing::run_command(tool("slam-batch") + " mission " + testing::shell_quote(*auv_) +
                                        " -o " + testing::shell_quote(out.string()) + " --json " + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(r.out);
  };
  const auto on = run("--camera off");
  ASSERT_TRUE(on.contains("sonar")) << on.dump();
  std::cout << "slam-batch sonar: " << on["sonar"].dump() << "\n";
  EXPECT_GT(on["sonar"]["frames"].get<int>(), 20);
  EXPECT_GE(on["sonar"]["accepted"].get<int>(), 3);
  const auto off = run("--camera off --sonar off");
  EXPECT_FALSE(off.contains("sonar")) << off.dump();
}

// The registrations themselves, from the true keyframe poses (the prior is then the truth): what the
// constraint covariance's floor (sigma_floor_m, sigma_floor_yaw_rad) was set from. Every accepted one must
// lie within its covariance of the truth (chi-square 3 dof below its 99.9 % quantile, 16.27).
TEST_F(SonarMission, RegistrationsFromTheTruePosesLieWithinTheirCovariance) {
  ASSERT_TRUE(sim_ok_);
  auto mg = posegraph::build_mission_graph(read_mission_inputs(*auv_), posegraph::MissionGraphOptions{});
  core::RunSummary read_summary("test");
  const eval::Trajectory truth = read_trajectory(*auv_, "/truth/pose", read_summary);
  const auto pairs = eval::associate(keyframes_of(mg.graph), truth, {}).pairs;
  posegraph::PoseGraph graph;
  std::map<posegraph::Key, geo::Pose3> true_pose;
  for (const auto& v : mg.graph.poses()) {
    posegraph::PoseVertex w = v;
    for (const auto& pr : pairs)
      if (pr.stamp_ns == *v.stamp_ns) w.T_world_body = pr.truth;
    true_pose[w.id] = w.T_world_body;
    graph.add_pose(w);
  }
  const SonarReport report = add_sonar_constraints(*auv_, graph, SonarFrontendOptions{});
  std::vector<double> chi2;
  double worst_lateral_m = 0, worst_yaw_rad = 0;
  for (const auto& f : graph.planar_constraints) {
    const geo::Pose3& a = true_pose.at(f.from);
    const geo::Pose3& b = true_pose.at(f.to);
    const double ya = geo::roll_pitch_yaw(a.q).yaw_rad, yb = geo::roll_pitch_yaw(b.q).yaw_rad;
    const Eigen::Vector2d d = (b.p_m - a.p_m).head<2>();
    const Eigen::Vector3d e(f.dx_m - (std::cos(ya) * d.x() + std::sin(ya) * d.y()),
                            f.dy_m - (-std::sin(ya) * d.x() + std::cos(ya) * d.y()),
                            geo::wrap_pi(f.dyaw_rad - geo::wrap_pi(yb - ya)));
    chi2.push_back(e.dot(f.information * e));
    worst_lateral_m = std::max(worst_lateral_m, std::abs(e.y()));
    worst_yaw_rad = std::max(worst_yaw_rad, std::abs(e.z()));
  }
  std::sort(chi2.begin(), chi2.end());
  std::cout << "from the true poses: " << report.candidates << " candidates, " << report.accepted
            << " accepted; chi2 median " << (chi2.empty() ? 0 : chi2[chi2.size() / 2]) << ", max "
            << (chi2.empty() ? 0 : chi2.back()) << "; worst lateral error " << worst_lateral_m
            << " m, worst heading error " << worst_yaw_rad << " rad\n";
  ASSERT_GE(report.accepted, 8u);
  EXPECT_LT(chi2.back(), 16.27);
}

// FLS frames whose sonar has no mounting record cannot be placed on the plane: an InputError naming the
// file and the sensor, not a silent skip.
TEST(SonarFrontend, FramesWithoutAMountingRecordAreAnInputErrorNamingTheFileAndTheSensor) {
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
  const std::string path = (dir / "no_mounting.auv").string();
  {
    auto sink = core::open_file_sink(path);
    log::McapWriter mcap(*sink);
    msg::ProtoWriter writer(mcap);
    for (const auto& v : graph.poses()) {
      ImagingPing ping;
      ping.set_stamp_ns(*v.stamp_ns);
      ping.set_sensor("fls_front");
      ping.set_beam_count(4);
      ping.set_range_count(4);
      for (int b = 0; b < 4; ++b) ping.add_beam_angles_rad(-0.3 + 0.2 * b);
      ping.set_start_range_m(1.0);
      ping.set_range_resolution_m(0.5);
      ping.mutable_samples()->set_format(SAMPLE_FORMAT_UINT8);
      ping.mutable_samples()->set_data(std::string(16, '\x40'));
      writer.write("/sonar/fls/fls_front", *v.stamp_ns, ping);
    }
    mcap.close();
    sink->commit();
  }
  std::string what = "no exception";
  try {
    add_sonar_constraints(path, graph, SonarFrontendOptions{});
  } catch (const core::InputError& e) {
    what = e.what();
  }
  EXPECT_NE(what.find("no_mounting.auv"), std::string::npos) << what;
  EXPECT_NE(what.find("auvkit.mounting.fls_front"), std::string::npos) << what;
  EXPECT_TRUE(graph.planar_constraints.empty());
}

}  // namespace
}  // namespace auvkit::tools
