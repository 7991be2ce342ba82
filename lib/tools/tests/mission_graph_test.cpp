// build_mission_graph on exact synthetic inputs (expected values by construction), and the whole chain
// read_mission_inputs -> build_mission_graph -> slam::optimize on an auv-sim mission, scored against the
// simulator's own /truth/pose (docs/slam/missions.md).
#include "posegraph/mission_graph.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "auvkit/slam.pb.h"
#include "core/error.h"
#include "eval/trajectory.h"
#include "geo/rotation.h"
#include "slam/solver.h"
#include "testing/read_topic.h"
#include "testing/testing.h"
#include "tools/mission_inputs.h"

namespace auvkit::tools {
namespace {

using posegraph::MissionGraphOptions;
using posegraph::MissionInputs;

constexpr std::uint64_t kT0 = 1'780'000'000'000'000'000ull;
constexpr std::uint64_t kSecond = 1'000'000'000ull;

// A vehicle on a straight line at constant attitude and body velocity: DVL at 4 Hz (dt = 0.25 s, a
// binary fraction so the sums are exact), AHRS at 20 Hz, depth at 10 Hz, for duration_s.
MissionInputs straight_line(double speed_mps, double pitch_rad, double heading_rad, double depth_m,
                            double duration_s) {
  MissionInputs in;
  for (std::uint64_t k = 0; k * kSecond / 4 <= static_cast<std::uint64_t>(duration_s * kSecond); ++k)
    in.dvl.push_back({kT0 + k * kSecond / 4, Eigen::Vector3d(speed_mps, 0, 0), true, 0.003});
  for (std::uint64_t k = 0; k * kSecond / 20 <= static_cast<std::uint64_t>(duration_s * kSecond); ++k)
    in.attitude.push_back({kT0 + k * kSecond / 20, 0.0, pitch_rad, heading_rad, 0.001, 0.001, 0.01});
  for (std::uint64_t k = 0; k * kSecond / 10 <= static_cast<std::uint64_t>(duration_s * kSecond); ++k)
    in.depth.push_back({kT0 + k * kSecond / 10, depth_m, 0.02});
  return in;
}

TEST(MissionGraphOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(MissionGraphOptions{}.check(), std::nullopt);
  MissionGraphOptions o;
  o.keyframe_distance_m = -1;
  EXPECT_EQ(o.check().value_or(""), "mission.keyframe_distance_m = -1, must be > 0");
  EXPECT_THROW(posegraph::build_mission_graph(straight_line(1, 0, 0, 5, 10), o), core::UsageError);
}

TEST(MissionGraph, NoDvlOrNoAttitudeIsAnInputError) {
  auto in = straight_line(1, 0, 0, 5, 10);
  in.dvl.clear();
  EXPECT_THROW(posegraph::build_mission_graph(in), core::InputError);
  in = straight_line(1, 0, 0, 5, 10);
  in.attitude.clear();
  EXPECT_THROW(posegraph::build_mission_graph(in), core::InputError);
}

// Heading north at 2 m/s, depth 12 m, no fixes: DR starts at the origin and is p(t) = (2 t, 0, 12)
// exactly; with a step of 0.5 m a keyframe falls every 10 samples (5 m), 100 s -> 41 keyframes.
TEST(MissionGraph, StraightLineDeadReckoningIsExactAndKeyframesEveryFiveMetres) {
  const auto in = straight_line(2.0, 0.0, 0.0, 12.0, 100.0);
  const auto mg = posegraph::build_mission_graph(in);
  ASSERT_EQ(mg.dead_reckoning.size(), 401u);
  EXPECT_FALSE(mg.dead_reckoning_started_at_fix);
  for (std::size_t k = 0; k < mg.dead_reckoning.size(); ++k) {
    const auto& [stamp, T] = mg.dead_reckoning[k];
    EXPECT_EQ(stamp, in.dvl[k].stamp_ns);
    EXPECT_NEAR((T.p_m - Eigen::Vector3d(0.5 * k, 0, 12)).norm(), 0.0, 1e-12) << k;
    EXPECT_NEAR(T.q.angularDistance(Eigen::Quaterniond::Identity()), 0.0, 1e-12);
  }
  EXPECT_EQ(mg.keyframes, 41u);
  const auto& g = mg.graph;
  ASSERT_EQ(g.poses().size(), 41u);
  for (std::size_t i = 0; i < g.poses().size(); ++i) {
    EXPECT_EQ(g.poses()[i].id, static_cast<posegraph::Key>(i));
    EXPECT_EQ(g.poses()[i].stamp_ns, kT0 + i * 10 * kSecond / 4);
  }
  EXPECT_TRUE(g.poses()[0].fixed);  // no fix: vertex 0 holds the gauge
  ASSERT_EQ(g.edges.size(), 40u);
  EXPECT_EQ(g.depths.size(), 41u);
  EXPECT_EQ(g.roll_pitch.size(), 41u);
  EXPECT_TRUE(g.positions.empty());
  for (const auto& e : g.edges) {
    EXPECT_EQ(e.kind, posegraph::EdgeKind::kOdometry);
    EXPECT_NEAR((e.T_from_to.p_m - Eigen::Vector3d(5, 0, 0)).norm(), 0.0, 1e-12);
    Eigen::LLT<Eigen::MatrixXd> llt(e.information);
    EXPECT_EQ(llt.info(), Eigen::Success);
  }
  // The noise model (mission_graph.cpp): heading variance sigma_h^2 = 2 * 0.01^2 + (1e-4)^2 * 2.5 s (two
  // AHRS readings and the random walk over the interval); across-track (y) variance = |d|^2 sigma_h^2 +
  // the DVL's 0.003^2 * 10 * 0.25^2.
  const Eigen::MatrixXd cov = g.edges[0].information.inverse();
  EXPECT_NEAR(cov(1, 1), 25 * (2e-4 + 1e-8 * 2.5) + 9e-6 * 10 * 0.0625, 1e-12);
  EXPECT_NEAR(cov(0, 0), 9e-6 * 10 * 0.0625, 1e-12);
  EXPECT_NEAR(cov(5, 5), 2e-4 + 1e-8 * 2.5, 1e-12);
}

// Heading 30 deg, pitch 5 deg nose up, 1.5 m/s, z integrated from the DVL: p(t) = p0 + 1.5 t (cos p cos h,
// cos p sin h, -sin p). A fix at t = 0 sets p0; a fix at 50.1 s binds the keyframe at 50.0 s, moved back
// 0.1 s along the velocity; a fix at 500 s is outside the DVL's span and skipped.
TEST(MissionGraph, PitchedLineWithFixes) {
  const double pitch = 5.0 * std::numbers::pi / 180, heading = 30.0 * std::numbers::pi / 180;
  auto in = straight_line(1.5, pitch, heading, 0.0, 100.0);
  in.depth.clear();
  const Eigen::Vector3d p0(10, 20, 30);
  const Eigen::Vector3d dir(std::cos(pitch) * std::cos(heading), std::cos(pitch) * std::sin(heading),
                            -std::sin(pitch));
  auto truth = [&](double t_s) { return Eigen::Vector3d(p0 + 1.5 * t_s * dir); };
  const Eigen::Matrix3d cov = Eigen::Vector3d(1.0, 1.0, 0.25).asDiagonal();
  in.fixes.push_back({kT0, p0, cov, true, "usbl"});
  in.fixes.push_back({kT0 + 50 * kSecond + kSecond / 10, truth(50.1), cov, true, "usbl"});
  in.fixes.push_back({kT0 + 500 * kSecond, truth(500), cov, false, "gnss"});
  MissionGraphOptions o;
  o.dr_depth_from_sensor = false;
  const auto mg = posegraph::build_mission_graph(in, o);
  EXPECT_TRUE(mg.dead_reckoning_started_at_fix);
  for (std::size_t k = 0; k < mg.dead_reckoning.size(); ++k)
    ASSERT_NEAR((mg.dead_reckoning[k].second.p_m - truth(0.25 * k)).norm(), 0.0, 1e-9) << k;
  EXPECT_EQ(mg.fixes_used, 2u);
  EXPECT_EQ(mg.fixes_skipped, 1u);
  EXPECT_FALSE(mg.graph.poses()[0].fixed);  // the fixes hold the gauge
  ASSERT_EQ(mg.graph.positions.size(), 2u);
  const auto& f = mg.graph.positions[1];
  const auto* v = mg.graph.find_pose(f.id);
  ASSERT_NE(v, nullptr);
  EXPECT_EQ(v->stamp_ns, kT0 + 50 * kSecond);
  EXPECT_NEAR((f.p_world_m - truth(50.0)).norm(), 0.0, 1e-9);
  EXPECT_FALSE(f.horizontal_only);
  EXPECT_NEAR((f.information - cov.inverse()).norm(), 0.0, 1e-12);
  // Consistent inputs: the optimum is the dead reckoning itself.
  auto g = mg.graph;
  const auto report = slam::optimize(g);
  EXPECT_TRUE(report.converged) << report.termination;
  for (const auto& pose : g.poses()) {
    const double t_s = static_cast<double>(*pose.stamp_ns - kT0) * 1e-9;
    EXPECT_NEAR((pose.T_world_body.p_m - truth(t_s)).norm(), 0.0, 1e-6) << pose.id;
  }
}

// ------------------------------------------------------------------------------------ auv-sim mission

std::string tool(const std::string& name) { return testing::shell_quote(testing::tool_path(name)); }

// The lawnmower scenario without its side-scan, IMU and altimeter (not used here, and the side-scan is
// what makes the simulation slow), written to dir.
std::filesystem::path nav_scenario(const testing::TempDir& dir, bool with_dvl = true) {
  std::ifstream file(testing::source_dir() / "data-samples/scenarios/lawnmower_sidescan.json");
  auto j = nlohmann::json::parse(file, nullptr, true, /*ignore_comments=*/true);
  nlohmann::json sensors = nlohmann::json::array();
  for (const auto& s : j["sensors"]) {
    const std::string type = s["type"];
    if (type == "sidescan" || type == "imu" || type == "altimeter" || (type == "dvl" && !with_dvl)) continue;
    sensors.push_back(s);
  }
  j["sensors"] = sensors;
  const auto path = dir / (with_dvl ? "nav.json" : "nodvl.json");
  std::ofstream(path) << j.dump(1);
  return path;
}

eval::Trajectory truth_of(const std::filesystem::path& auv) {
  eval::Trajectory truth;
  for (const auto& s : testing::read_topic<NavState>(auv, "/truth/pose")) {
    geo::Pose3 T;
    T.p_m = Eigen::Vector3d(s.position_m().x(), s.position_m().y(), s.position_m().z());
    T.q = Eigen::Quaterniond(s.orientation().w(), s.orientation().x(), s.orientation().y(),
                             s.orientation().z());
    truth.push_back({s.stamp_ns(), T});
  }
  return truth;
}

TEST(MissionInputs, FileWithoutDvlIsAnInputErrorNamingIt) {
  testing::TempDir dir;
  const auto auv = (dir / "nodvl.auv").string();
  const auto r =
      testing::run_command(tool("auv-sim") + " " + testing::shell_quote(nav_scenario(dir, false).string()) +
                           " --duration 5 -q -o " + testing::shell_quote(auv));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  try {
    read_mission_inputs(auv);
    FAIL() << "no exception";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nodvl.auv"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("DvlVelocity"), std::string::npos) << e.what();
  }
}

// 300 s of the lawnmower (the first line and its turn): AHRS with a 1 deg constant heading bias (the
// scenario's defaults, docs/sim/nav-sensors.md), DVL bottom lock, depth, USBL fixes every 5 s.
TEST(MissionGraphSim, SolvedKeyframesBeatDeadReckoningAgainstTruth) {
  testing::TempDir dir;
  const auto auv = dir / "nav.auv";
  const auto r =
      testing::run_command(tool("auv-sim") + " " + testing::shell_quote(nav_scenario(dir).string()) +
                           " --duration 300 -q -o " + testing::shell_quote(auv.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  std::string notes;
  const MissionInputs in = read_mission_inputs(auv.string(), &notes);
  // The counts are the file's own: every message of each topic.
  EXPECT_EQ(in.dvl.size(), testing::read_topic<DvlVelocity>(auv, "/nav/dvl").size());
  EXPECT_EQ(in.attitude.size(), testing::read_topic<Attitude>(auv, "/nav/attitude").size());
  EXPECT_EQ(in.depth.size(), testing::read_topic<Depth>(auv, "/nav/depth").size());
  const auto fix_messages = testing::read_topic<PositionFix>(auv, "/nav/fix");
  ASSERT_GT(fix_messages.size(), 20u);
  EXPECT_EQ(in.fixes.size(), fix_messages.size());

  auto mg = posegraph::build_mission_graph(in);
  // Every fix lies within the DVL's span (both start at t = 0 and run 300 s): one factor each.
  EXPECT_EQ(mg.fixes_used, fix_messages.size());
  EXPECT_EQ(mg.graph.positions.size(), fix_messages.size());
  EXPECT_EQ(mg.fixes_skipped, 0u);
  EXPECT_EQ(mg.fixes_default_covariance, 0u);

  const eval::Trajectory truth = truth_of(auv);
  eval::Trajectory dr, dr_keyframes, solved;
  for (const auto& [t, T] : mg.dead_reckoning) dr.push_back({t, T});
  for (const auto& v : mg.graph.poses()) dr_keyframes.push_back({*v.stamp_ns, v.T_world_body});

  const auto report = slam::optimize(mg.graph);
  EXPECT_TRUE(report.converged) << report.termination;
  for (const auto& v : mg.graph.poses()) solved.push_back({*v.stamp_ns, v.T_world_body});

  // No alignment: every estimate is in the world frame, as an operator would see it.
  eval::TrajectoryEvalOptions eo;
  eo.alignment = eval::Alignment::kNone;
  const auto ate_dr = eval::evaluate_trajectory(dr, truth, eo).ate;
  const auto ate_dr_kf = eval::evaluate_trajectory(dr_keyframes, truth, eo).ate;
  const auto ate_slam = eval::evaluate_trajectory(solved, truth, eo).ate;
  std::cout << "keyframes " << mg.keyframes << ", fixes " << mg.fixes_used << ", solve " << report.iterations
            << " iterations\n"
            << "ATE DR (every DVL sample): rmse " << ate_dr.translation_m.rmse << " m, max "
            << ate_dr.translation_m.max << " m, rotation rmse " << ate_dr.rotation_rad.rmse << " rad\n"
            << "ATE DR (keyframes):        rmse " << ate_dr_kf.translation_m.rmse << " m\n"
            << "ATE SLAM (keyframes):      rmse " << ate_slam.translation_m.rmse << " m, max "
            << ate_slam.translation_m.max << " m, vertical max " << ate_slam.vertical_m.max
            << " m, rotation rmse " << ate_slam.rotation_rad.rmse << " rad\n"
            << notes;
  // Measured (docs/slam/missions.md): DR 3.08 m, SLAM 0.13 m rmse. A 4x margin on the ratio (0.043) and
  // on the SLAM figure leaves room for solver changes but not for a broken factor or frame.
  EXPECT_LT(ate_slam.translation_m.rmse, 0.2 * ate_dr_kf.translation_m.rmse);
  EXPECT_LT(ate_slam.translation_m.rmse, 0.5);
  EXPECT_GT(ate_dr_kf.translation_m.rmse, 1.0);  // the scenario's 1 deg heading bias does show in the DR
  EXPECT_LT(ate_slam.vertical_m.max, 0.1);
}

}  // namespace
}  // namespace auvkit::tools

namespace auvkit::tools {
namespace {

// The tool end to end, as a user runs it: auv-sim -> slam-batch mission -> auv-eval trajectory on both
// topics it writes. auv-eval measures against /truth/pose independently of the code under test.
TEST(SlamBatchMission, TrajectoryOnNavPoseBeatsDeadReckoningInAuvEval) {
  testing::TempDir dir;
  const auto sim = dir / "sim.auv";
  const auto out = dir / "out.auv";
  ASSERT_EQ(testing::run_command(tool("auv-sim") + " " + testing::shell_quote(nav_scenario(dir).string()) +
                                 " --duration 300 -q -o " + testing::shell_quote(sim.string()))
                .exit_code,
            0);
  auto r = testing::run_command(tool("slam-batch") + " mission " + testing::shell_quote(sim.string()) +
                                " -o " + testing::shell_quote(out.string()) + " --covariances --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  EXPECT_EQ(summary["fixes_used"].get<int>(), 61);  // every USBL fix of 300 s at 0.2 Hz
  EXPECT_TRUE(summary["converged"].get<bool>());
  auto ate = [&](const std::string& topic) {
    auto e = testing::run_command(tool("auv-eval") + " trajectory " + testing::shell_quote(out.string()) +
                                  " --topic " + topic + " --json");
    EXPECT_EQ(e.exit_code, 0) << e.err;
    return nlohmann::json::parse(e.out);
  };
  const auto slam = ate("/nav/pose");
  const auto dr = ate("/nav/dead_reckoning");
  const double slam_rmse = slam["ate_rmse_m"].get<double>();
  const double dr_rmse = dr["ate_rmse_m"].get<double>();
  std::cout << "ATE RMSE: slam-batch mission " << slam_rmse << " m, dead reckoning " << dr_rmse << " m\n";
  EXPECT_LT(slam_rmse, 0.5);
  EXPECT_LT(slam_rmse, 0.2 * dr_rmse);
  // The covariances went into /nav/pose: 36 values, positive variances.
  const auto poses = testing::read_topic<NavState>(out, "/nav/pose");
  ASSERT_EQ(poses.size(), summary["keyframes"].get<std::size_t>());
  ASSERT_EQ(poses[10].pose_covariance_size(), 36);
  EXPECT_GT(poses[10].pose_covariance(0), 0.0);
  // The factor graph on /slam/graph: every keyframe, an odometry edge between consecutive ones, a depth
  // factor per keyframe and a position factor per fix used.
  const auto graphs = testing::read_topic<auvkit::PoseGraph>(out, "/slam/graph");
  ASSERT_EQ(graphs.size(), 1u);
  const auto keyframes = summary["keyframes"].get<int>();
  EXPECT_EQ(graphs[0].nodes_size(), keyframes);
  std::map<int, int> by_type;
  for (const auto& f : graphs[0].factors()) ++by_type[f.type()];
  EXPECT_EQ(by_type[GraphFactor::TYPE_RELATIVE_POSE3], keyframes - 1);
  EXPECT_EQ(by_type[GraphFactor::TYPE_ABSOLUTE_POSITION], 61);
  EXPECT_EQ(by_type[GraphFactor::TYPE_ABSOLUTE_DEPTH], keyframes);
  EXPECT_EQ(graphs[0].nodes(10).covariance_size(), 36);
  EXPECT_EQ(graphs[0].status(), "converged");
  // A mission cut off mid-file still gives its trajectory up to the damage, with exit 4 naming the file.
  {
    // Small chunks (auvlog cat rewrites it), so that the cut leaves whole chunks before it.
    const auto cut = dir / "cut.auv";
    ASSERT_EQ(testing::run_command(tool("auvlog") + " cat " + testing::shell_quote(sim.string()) +
                                   " --chunk-size 65536 -o " + testing::shell_quote(cut.string()))
                  .exit_code,
              0);
    std::filesystem::resize_file(cut, std::filesystem::file_size(cut) * 2 / 3);
    auto c = testing::run_command(tool("slam-batch") + " mission " + testing::shell_quote(cut.string()) +
                                  " -o " + testing::shell_quote((dir / "cut_out.auv").string()));
    EXPECT_EQ(c.exit_code, 4) << c.err;
    EXPECT_NE(c.err.find("cut.auv"), std::string::npos) << c.err;
    const auto cut_poses = testing::read_topic<NavState>(dir / "cut_out.auv", "/nav/pose");
    EXPECT_GT(cut_poses.size(), poses.size() / 3);
    EXPECT_LT(cut_poses.size(), poses.size());
  }
  // The input passed through.
  EXPECT_EQ(testing::read_topic<NavState>(out, "/truth/pose").size(),
            testing::read_topic<NavState>(sim, "/truth/pose").size());
}

}  // namespace
}  // namespace auvkit::tools
