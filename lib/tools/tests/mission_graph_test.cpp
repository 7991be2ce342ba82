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

#include "auvkit/detection.pb.h"
#include "auvkit/nav.pb.h"
#include "auvkit/slam.pb.h"
#include "auvkit/truth.pb.h"
#include "core/error.h"
#include "core/io.h"
#include "eval/trajectory.h"
#include "geo/rotation.h"
#include "log/writer.h"
#include "msg/proto_io.h"
#include "slam/solver.h"
#include "submap/submap_slam.h"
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

// ------------------------------------------------------------------------------------ landmarks

// An out-and-back: north at 1 m/s for 100 s along y = 0, then south back along the same line (the turn
// is instantaneous at t = 100 s). DVL 4 Hz, AHRS 20 Hz, depth 12 m. Exact: DR = truth.
MissionInputs out_and_back() {
  MissionInputs in;
  const std::uint64_t end = 200 * kSecond;
  for (std::uint64_t t = 0; t <= end; t += kSecond / 4)
    in.dvl.push_back({kT0 + t, Eigen::Vector3d(1.0, 0, 0), true, 0.003});
  for (std::uint64_t t = 0; t <= end; t += kSecond / 20)
    in.attitude.push_back(
        {kT0 + t, 0.0, 0.0, t < 100 * kSecond ? 0.0 : std::numbers::pi, 0.001, 0.001, 0.01});
  for (std::uint64_t t = 0; t <= end; t += kSecond / 10) in.depth.push_back({kT0 + t, 12.0, 0.02});
  return in;
}
// The dead-reckoned (= true, by construction) pose of out_and_back at t_s. The DR's trapezoid over the
// DVL interval that ends at the turn (99.75 s to 100 s) averages +1 and -1 m/s: no motion there, so after
// the turn x = 99.75 - (t - 100).
geo::Pose3 out_and_back_pose(double t_s) {
  geo::Pose3 T;
  if (t_s < 100) {
    T.p_m = Eigen::Vector3d(t_s, 0, 12);
  } else {
    T.p_m = Eigen::Vector3d(99.75 - (t_s - 100), 0, 12);
    T.q = geo::from_roll_pitch_yaw(0, 0, std::numbers::pi);
  }
  return T;
}
posegraph::LandmarkSighting sighting_of(const Eigen::Vector3d& p_world, double t_s, std::uint64_t id,
                                        double sigma_m = 0.1) {
  posegraph::LandmarkSighting s;
  s.stamp_ns = kT0 + static_cast<std::uint64_t>(std::llround(t_s * 1e9));
  s.p_body_m = out_and_back_pose(t_s).inverse() * p_world;
  s.covariance = sigma_m * sigma_m * Eigen::Matrix3d::Identity();
  s.source = "/detect/test";
  s.detection_id = id;
  s.class_name = "object";
  return s;
}

// Two objects seen on the way out and again on the way back, from the other side (sightings between
// DVL samples): the gate joins them, each becomes one landmark at its true position (by construction,
// the DR is exact), and each observation, moved to its keyframe, points at it.
TEST(MissionGraphLandmarks, RevisitedObjectsBecomeOneLandmarkEachAtTheirTruePositions) {
  auto in = out_and_back();
  const Eigen::Vector3d a(50, 15, 20), b(70, -20, 20);
  in.sightings = {sighting_of(a, 40.1, 1), sighting_of(a, 41.3, 2), sighting_of(b, 66.7, 3),
                  sighting_of(a, 150.2, 4), sighting_of(b, 131.9, 5)};
  const auto mg = posegraph::build_mission_graph(in);
  EXPECT_EQ(mg.landmarks.sightings, 5u);
  EXPECT_EQ(mg.landmarks.new_landmarks, 2u);
  EXPECT_EQ(mg.landmarks.by_gate, 3u);
  EXPECT_EQ(mg.landmarks.ambiguous, 0u);
  ASSERT_EQ(mg.graph.landmarks().size(), 2u);
  ASSERT_EQ(mg.graph.observations.size(), 5u);
  EXPECT_EQ(mg.landmark_info[0].sightings, 3u);
  EXPECT_EQ(mg.landmark_info[0].id, static_cast<posegraph::Key>(mg.keyframes));  // after the poses
  EXPECT_NEAR((mg.graph.landmarks()[0].p_world_m - a).norm(), 0.0, 1e-6);
  EXPECT_NEAR((mg.graph.landmarks()[1].p_world_m - b).norm(), 0.0, 1e-6);
  for (const auto& o : mg.graph.observations) {
    const auto* pose = mg.graph.find_pose(o.pose);
    const auto* lm = mg.graph.find_landmark(o.landmark);
    ASSERT_TRUE(pose && lm);
    EXPECT_NEAR((pose->T_world_body * o.p_body_m - lm->p_world_m).norm(), 0.0, 1e-6) << o.source.file;
  }
  EXPECT_EQ(mg.sighting_landmark[3], mg.graph.landmarks()[0].id);
  EXPECT_EQ(mg.sighting_landmark[4], mg.graph.landmarks()[1].id);
  // Consistent: the solve keeps everything where it is.
  auto g = mg.graph;
  slam::optimize(g);
  EXPECT_NEAR((g.landmarks()[0].p_world_m - a).norm(), 0.0, 1e-4);
  // Off: no landmark, no observation.
  MissionGraphOptions off;
  off.use_landmarks = false;
  EXPECT_TRUE(posegraph::build_mission_graph(in, off).graph.observations.empty());
}

// Conservative association (expected counts worked by hand in the comments, sigma 0.1 m, floors 0.1 m):
// two objects 0.6 m apart are separate landmarks (d2 = 0.36 / 0.02 = 18 > 11.34); a sighting midway
// is within the gate of both (d2 about 5.5 each) and is dropped as ambiguous; an object seen once stays
// out of the graph; two sightings 10 m apart with one track id are joined by the track.
TEST(MissionGraphLandmarks, AmbiguousSightingsAreDroppedSingletonsLeftOutTracksJoined) {
  auto in = out_and_back();
  const Eigen::Vector3d a(50, 15, 20), b(50, 15.6, 20);
  in.sightings = {sighting_of(a, 40.0, 1),           sighting_of(b, 41.0, 2),
                  sighting_of(a, 42.0, 3),           sighting_of(b, 43.0, 4),
                  sighting_of((a + b) / 2, 44.0, 5), sighting_of(Eigen::Vector3d(20, -30, 20), 10.0, 6)};
  auto t1 = sighting_of(Eigen::Vector3d(80, 20, 20), 70.0, 7);
  auto t2 = sighting_of(Eigen::Vector3d(90, 20, 20), 75.0, 8);
  t1.track_id = t2.track_id = 42;
  in.sightings.push_back(t1);
  in.sightings.push_back(t2);
  MissionGraphOptions o;
  o.landmark_sigma_floor_horizontal_m = o.landmark_sigma_floor_vertical_m = 0.1;
  const auto mg = posegraph::build_mission_graph(in, o);
  EXPECT_EQ(mg.landmarks.ambiguous, 1u);
  EXPECT_EQ(mg.landmarks.new_landmarks, 4u);  // a, b, the singleton, the track
  EXPECT_EQ(mg.landmarks.by_gate, 2u);
  EXPECT_EQ(mg.landmarks.by_track, 1u);
  EXPECT_EQ(mg.landmarks.too_few_sightings, 1u);
  EXPECT_EQ(mg.graph.landmarks().size(), 3u);
  EXPECT_EQ(mg.graph.observations.size(), 6u);
  EXPECT_FALSE(mg.sighting_landmark[4].has_value());  // the ambiguous one
  EXPECT_FALSE(mg.sighting_landmark[5].has_value());  // the singleton
  EXPECT_EQ(mg.landmark_info[2].track_id, std::optional<std::uint64_t>(42));
  // A sighting with a broken covariance is an input error naming it.
  in.sightings[0].covariance(0, 0) = -1;
  try {
    posegraph::build_mission_graph(in, o);
    FAIL() << "no exception";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/detect/test #1"), std::string::npos) << e.what();
  }
  o.landmark_gate_probability = 1.5;
  EXPECT_EQ(o.check().value_or(""), "mission.landmark_gate_probability = 1.5, must be in (0, 1)");
}

// sidescan_sighting by hand: level vehicle heading north, sonar 0.6 m forward and 0.25 m below the body
// origin, axes = body axes; slant range 10 m at altitude 6 m: ground range sqrt(100 - 36) = 8 m.
TEST(SidescanSighting, LevelStarboardAndPortByHand) {
  SidescanSightingModel m;
  m.sample_spacing_m = 0.05;
  m.beam_width_along_rad = 0.01;
  m.object_extent_sigma_m = 0.2;
  m.seabed_relief_sigma_m = 0.3;
  geo::Pose3 T_body_sonar;
  T_body_sonar.p_m = Eigen::Vector3d(0.6, 0, 0.25);
  const auto stbd = sidescan_sighting(10.0, std::numbers::pi / 2, 6.0, 0.4, Eigen::Quaterniond::Identity(),
                                      T_body_sonar, m);
  EXPECT_NEAR((stbd.p_body_m - Eigen::Vector3d(0.6, 8.0, 6.25)).norm(), 0.0, 1e-12);
  // var_along = (0.01 * 10)^2 / 12 + 0.2^2; var_range = 0.05^2 / 12 + 0.2^2; var_h = 0.4^2 + 0.3^2;
  // across = (r/g)^2 var_range + (h/g)^2 var_h; cov(across, down) = -(h/g) var_h; down = var_h.
  const double var_a = 0.01 / 12 + 0.04, var_r = 0.0025 / 12 + 0.04, var_h = 0.25;
  Eigen::Matrix3d expected;
  expected << var_a, 0, 0, 0, 1.5625 * var_r + 0.5625 * var_h, -0.75 * var_h, 0, -0.75 * var_h, var_h;
  EXPECT_NEAR((stbd.covariance - expected).norm(), 0.0, 1e-12) << stbd.covariance;
  const auto port = sidescan_sighting(10.0, -std::numbers::pi / 2, 6.0, 0.4, Eigen::Quaterniond::Identity(),
                                      T_body_sonar, m);
  EXPECT_NEAR((port.p_body_m - Eigen::Vector3d(0.6, -8.0, 6.25)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(port.covariance(1, 2), 0.75 * var_h, 1e-12);
  // Inside the water column: an input error, not a point.
  EXPECT_THROW(
      sidescan_sighting(5.0, std::numbers::pi / 2, 6.0, 0.4, Eigen::Quaterniond::Identity(), T_body_sonar, m),
      core::InputError);
}

// Rolled 0.1 rad heading east: the seabed point does not move in the world (the zero-Doppler plane is the
// same; docs/georef.md), so in world it is the sonar + 8 m to starboard (south, -x) + 6 m down, and in
// body axes R^T of that: R^T = Rx(-0.1) Rz(-90 deg), Rz(-90 deg)(-8, 0, 6) = (0, 8, 6).
TEST(SidescanSighting, RolledVehicleHeadingEastByHand) {
  const double roll = 0.1;
  geo::Pose3 T_body_sonar;
  T_body_sonar.p_m = Eigen::Vector3d(0.6, 0, 0.25);
  const auto s = sidescan_sighting(10.0, std::numbers::pi / 2, 6.0, 0.1,
                                   geo::from_roll_pitch_yaw(roll, 0, std::numbers::pi / 2), T_body_sonar, {});
  const Eigen::Vector3d expected(0.6, 0 + 8 * std::cos(roll) + 6 * std::sin(roll),
                                 0.25 - 8 * std::sin(roll) + 6 * std::cos(roll));
  EXPECT_NEAR((s.p_body_m - expected).norm(), 0.0, 1e-12) << s.p_body_m.transpose();
}

// A Detections message that does not parse: an input error naming the file and the message.
TEST(MissionInputs, BadDetectionsMessageIsAnInputErrorNamingTheFile) {
  testing::TempDir dir;
  const std::string path = (dir / "bad_detections.auv").string();
  {
    auto sink = core::open_file_sink(path);
    log::McapWriter mcap(*sink);
    msg::ProtoWriter writer(mcap);
    const uint16_t ch = writer.channel<Detections>("/detect/sonar/sss/sss/highlight_shadow");
    const std::string garbage = "\x0a\xff\xff\xff\xff\xff\xff\xff\xff\xff\x01not a detection";
    mcap.write_message(
        ch, kT0, kT0,
        std::span<const std::byte>(reinterpret_cast<const std::byte*>(garbage.data()), garbage.size()));
    mcap.close();
    sink->commit();
  }
  try {
    read_mission_inputs(path);
    FAIL() << "no exception";
  } catch (const core::InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad_detections.auv"), std::string::npos) << what;
    EXPECT_NE(what.find("auvkit.Detections"), std::string::npos) << what;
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

namespace auvkit::tools {
namespace {

// ------------------------------------------------------------------------------------ landmarks, auv-sim

// The lawnmower survey shortened so that it revisits its objects quickly: two 120 m lines 40 m apart (the
// vehicle passes each object between them once northbound and once southbound, on opposite sides of
// it), extra mine-like objects between the lines, and NO absolute fixes (GNSS and USBL removed: only
// landmarks can correct the drift). The AHRS heading bias wanders (Gauss-Markov, 3 deg, tau 60 s) and
// the DVL has a 2 % scale error: a constant heading bias alone would only rotate the whole dead
// reckoning rigidly, which no relative measurement can see. The IMU is removed (not used, slow).
std::filesystem::path landmark_scenario(const testing::TempDir& dir) {
  std::ifstream file(testing::source_dir() / "data-samples/scenarios/lawnmower_sidescan.json");
  auto j = nlohmann::json::parse(file, nullptr, true, /*ignore_comments=*/true);
  nlohmann::json sensors = nlohmann::json::array();
  for (auto s : j["sensors"]) {
    const std::string type = s["type"];
    if (type == "imu" || type == "gnss" || type == "usbl") continue;
    if (type == "ahrs") {
      s["heading_bias_stddev_deg"] = 3.0;
      s["heading_bias_tau_s"] = 60.0;
    }
    if (type == "dvl") s["velocity_scale_factor"] = 0.02;
    sensors.push_back(s);
  }
  j["sensors"] = sensors;
  j["mission"]["origin_m"] = {-110, -120};
  j["mission"]["line_length_m"] = 120;
  j["mission"]["line_spacing_m"] = 40;
  j["mission"]["line_count"] = 2;
  auto& objects = j["world"]["objects"];
  objects.push_back({{"id", 101},
                     {"class", "mine_like"},
                     {"shape", "sphere"},
                     {"position_m", {-90, -100}},
                     {"radius_m", 0.5}});
  objects.push_back({{"id", 102},
                     {"class", "mine_like"},
                     {"shape", "cylinder"},
                     {"position_m", {-25, -105}},
                     {"length_m", 1.8},
                     {"diameter_m", 0.5},
                     {"yaw_deg", 60}});
  objects.push_back({{"id", 103},
                     {"class", "mine_like"},
                     {"shape", "box"},
                     {"position_m", {0, -95}},
                     {"size_m", {1.2, 0.8, 0.5}},
                     {"yaw_deg", 20}});
  const auto path = dir / "landmarks.json";
  std::ofstream(path) << j.dump(1);
  return path;
}

class LandmarkSurvey : public ::testing::Test {
 protected:
  // Simulated and detected once: auv-sim -> detect (the side-scan cascade, which finds more of the objects
  // than highlight/shadow does here: 26 detections against 10; navigation from the stream: with no fixes
  // the detections carry range and bearing, not world positions).
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    auto r = testing::run_command(
        tool("auv-sim") + " " + testing::shell_quote(landmark_scenario(*dir_).string()) + " --duration " +
        std::to_string(kDuration_s) + " -q -o " + testing::shell_quote(path("sim")));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    r = testing::run_command(
        tool("detect") + " " + testing::shell_quote(path("sim")) + " --sss cascade --cascade " +
        testing::shell_quote((testing::source_dir() / "data-samples/models/sss_cascade.txt").string()) +
        " -q -o " + testing::shell_quote(path("det")));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& what) { return (*dir_ / (what + ".auv")).string(); }
  static constexpr int kDuration_s = 215;
  static testing::TempDir* dir_;
};
testing::TempDir* LandmarkSurvey::dir_ = nullptr;

// Truth objects (first /truth/objects message; they do not move).
std::vector<std::pair<std::uint64_t, Eigen::Vector3d>> truth_objects(const std::string& sim) {
  std::vector<std::pair<std::uint64_t, Eigen::Vector3d>> out;
  const auto msgs = testing::read_topic<TruthObjects>(sim, "/truth/objects");
  if (msgs.empty()) return out;
  for (const auto& o : msgs.front().objects())
    out.push_back({o.id(), Eigen::Vector3d(o.position_m().x(), o.position_m().y(), o.position_m().z())});
  return out;
}

// The chain as a user runs it: slam-batch mission with and without landmarks, auv-eval trajectory on
// both and on the dead reckoning. Without fixes the world frame's origin and heading are unobservable
// (the DR starts at the world origin), so the ATE is taken after a 4-DOF alignment (yaw + translation:
// docs/metrics.md), which removes the gauge and nothing else.
TEST_F(LandmarkSurvey, LandmarksBeatNavigationOnlyAndDeadReckoningInAuvEval) {
  const std::string lm = path("lm"), nolm = path("nolm");
  auto r =
      testing::run_command(tool("slam-batch") + " mission " + testing::shell_quote(path("det")) + " -o " +
                           testing::shell_quote(lm) + " --detections '/cascade$' --landmarks-csv " +
                           testing::shell_quote((*dir_ / "landmarks.csv").string()) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto summary = nlohmann::json::parse(r.out);
  r = testing::run_command(tool("slam-batch") + " mission " + testing::shell_quote(path("det")) + " -o " +
                           testing::shell_quote(nolm) + " --detections '/cascade$' --landmarks off --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto ate = [&](const std::string& file, const std::string& topic) {
    auto e = testing::run_command(tool("auv-eval") + " trajectory " + testing::shell_quote(file) +
                                  " --topic " + topic + " --align 4dof --json");
    EXPECT_EQ(e.exit_code, 0) << e.err;
    return nlohmann::json::parse(e.out)["ate_rmse_m"].get<double>();
  };
  const double with_lm = ate(lm, "/nav/pose"), without = ate(nolm, "/nav/pose"),
               dr = ate(nolm, "/nav/dead_reckoning");
  std::cout << "landmarks: " << summary["landmarks"].dump() << "\nATE RMSE (4-DOF aligned): with landmarks "
            << with_lm << " m, without " << without << " m, dead reckoning " << dr << " m\n";
  // Measured (docs/slam/missions.md): 6 landmarks; ATE 0.90 m with landmarks, 1.42 m without, 1.37 m DR.
  EXPECT_GE(summary["landmarks"]["landmarks"].get<int>(), 4);
  EXPECT_LT(with_lm, 0.8 * without);
  EXPECT_LT(without, 1.05 * dr);  // no absolute information: the graph is the dead reckoning
  // /slam/landmarks: one LandmarkMap with every landmark vertex.
  const auto maps = testing::read_topic<LandmarkMap>(lm, "/slam/landmarks");
  ASSERT_EQ(maps.size(), 1u);
  EXPECT_EQ(maps[0].landmarks_size(), summary["landmarks"]["landmarks"].get<int>());
  EXPECT_TRUE(testing::read_topic<LandmarkMap>(nolm, "/slam/landmarks").empty());

  // The landmarks against the truth objects, in the truth frame through the trajectory's own 4-DOF
  // alignment (the landmarks share the solution's gauge).
  eval::Trajectory solved;
  for (const auto& s : testing::read_topic<NavState>(lm, "/nav/pose")) {
    geo::Pose3 T;
    T.p_m = Eigen::Vector3d(s.position_m().x(), s.position_m().y(), s.position_m().z());
    T.q = Eigen::Quaterniond(s.orientation().w(), s.orientation().x(), s.orientation().y(),
                             s.orientation().z());
    solved.push_back({s.stamp_ns(), T});
  }
  const auto pairs = eval::associate(solved, truth_of(path("sim")), {}).pairs;
  const auto S = eval::align(pairs, eval::Alignment::kFourDof);
  const auto objects = truth_objects(path("sim"));
  ASSERT_FALSE(objects.empty());
  std::vector<double> errors;
  for (const auto& l : maps[0].landmarks()) {
    const Eigen::Vector3d p =
        S.apply(Eigen::Vector3d(l.position_m().x(), l.position_m().y(), l.position_m().z()));
    double best = 1e9;
    std::uint64_t id = 0;
    for (const auto& [oid, q] : objects)
      if ((p - q).head<2>().norm() < best) best = (p - q).head<2>().norm(), id = oid;
    std::cout << "landmark " << l.id() << " (" << l.observation_count() << " sightings): nearest object "
              << id << " at " << best << " m horizontally\n";
    if (best < 5.0) errors.push_back(best);
  }
  ASSERT_GE(errors.size(), 3u);
  double sum2 = 0;
  for (double e : errors) sum2 += e * e;
  const double rms = std::sqrt(sum2 / static_cast<double>(errors.size()));
  std::cout << errors.size() << " landmarks within 5 m of a truth object: horizontal rms " << rms << " m\n";
  EXPECT_LT(rms, 2.0);  // measured 1.26 m (the trajectory itself is 0.90 m rms off after alignment)
}

// Association scored against the truth: each sighting is placed in the world from the TRUE pose at its
// stamp and named by the truth object within 3 m of it (none: a seabed rock or clutter). A landmark's
// sightings should all name the same object.
TEST_F(LandmarkSurvey, AssociationsAgreeWithTheTruthObjects) {
  std::string notes;
  MissionReadOptions ro;
  ro.detections_regex = "/cascade$";
  const MissionInputs in = read_mission_inputs(path("det"), &notes, ro);
  ASSERT_GT(in.sightings.size(), 5u) << notes;
  const auto mg = posegraph::build_mission_graph(in);
  const auto truth = truth_of(path("sim"));
  const auto objects = truth_objects(path("sim"));
  std::map<posegraph::Key, std::map<std::int64_t, int>> votes;  // landmark -> truth id (-1 none) -> count
  std::size_t near_truth = 0;
  for (std::size_t i = 0; i < in.sightings.size(); ++i) {
    const auto& s = in.sightings[i];
    eval::Trajectory one{{s.stamp_ns, geo::Pose3{}}};
    const auto pr = eval::associate(one, truth, {}).pairs;
    if (pr.empty()) continue;
    const Eigen::Vector3d p = pr[0].truth * s.p_body_m;
    std::int64_t id = -1;
    for (const auto& [oid, q] : objects)
      if ((p - q).head<2>().norm() < 3.0) id = static_cast<std::int64_t>(oid);
    near_truth += id >= 0;
    if (mg.sighting_landmark[i]) ++votes[*mg.sighting_landmark[i]][id];
  }
  std::size_t wrong = 0, in_graph = 0;
  for (const auto& [landmark, count] : votes) {
    int total = 0, most = 0;
    for (const auto& [id, c] : count) total += c, most = std::max(most, c);
    wrong += static_cast<std::size_t>(total - most);
    in_graph += static_cast<std::size_t>(total);
  }
  std::cout << in.sightings.size() << " sightings (" << near_truth << " within 3 m of a truth object), "
            << mg.landmarks.new_landmarks << " landmarks started, " << mg.landmarks.landmarks_in_graph
            << " in the graph with " << in_graph << " observations, " << mg.landmarks.ambiguous
            << " ambiguous, " << wrong << " observations disagreeing with their landmark's majority object\n"
            << notes;
  EXPECT_GE(near_truth, 4u);
  EXPECT_LE(wrong, in_graph / 10);
}

// The two landmark back ends on the same mission and the same sightings: EKF submap SLAM with JCBB
// (lib/submap, docs/slam/submaps.md) beside the pose graph with landmark observations, both scored on the
// same 4-DOF-aligned ATE against /truth/pose (the "compare it with the pose graph").
TEST_F(LandmarkSurvey, EkfSubmapSlamBesideThePoseGraph) {
  MissionReadOptions ro;
  ro.detections_regex = "/cascade$";
  const MissionInputs in = read_mission_inputs(path("det"), nullptr, ro);
  ASSERT_GT(in.sightings.size(), 5u);
  const auto truth = truth_of(path("sim"));
  eval::TrajectoryEvalOptions eo;
  eo.alignment = eval::Alignment::kFourDof;
  auto ate = [&](const std::vector<std::pair<std::uint64_t, geo::Pose3>>& poses) {
    eval::Trajectory t;
    for (const auto& [stamp, T] : poses) t.push_back({stamp, T});
    return eval::evaluate_trajectory(t, truth, eo).ate.translation_m.rmse;
  };

  // The EKF's heading random walk stands for the scenario's AHRS bias wander (a first-order Gauss-Markov
  // process of 3 deg over tau = 60 s: sigma sqrt(2 / tau) = 0.0524 * 0.183 = 0.0096 rad/sqrt(s)); the
  // pose graph gets the same drift through the AHRS's stated sigma.
  submap::SubmapSlamOptions eko;
  eko.ekf.heading_random_walk_rad_per_sqrt_s = 0.0096;
  // The cascade sees an object about once per pass, so a second sighting comes on the next line minutes
  // later: a submap must live that long to hold both (the default tentative timeout keeps a tentative
  // landmark until its submap ends).
  eko.ekf.max_position_sigma_m = 10;
  const auto ekf = submap::run_submap_slam(in, in.sightings, eko);
  submap::SubmapSlamOptions eko_10s = eko;
  eko_10s.ekf.tentative_timeout_s = 10;  // the former default
  const auto ekf_10s = submap::run_submap_slam(in, in.sightings, eko_10s);
  auto mg = posegraph::build_mission_graph(in);
  slam::SolverOptions so;
  so.losses[static_cast<std::size_t>(slam::FactorType::kLandmark)] = {slam::RobustLoss::Kind::kHuber, 2.0};
  ASSERT_TRUE(slam::optimize(mg.graph, so).converged);
  std::vector<std::pair<std::uint64_t, geo::Pose3>> graph;
  for (const auto& v : mg.graph.poses()) graph.push_back({*v.stamp_ns, v.T_world_body});

  const double ate_smoothed = ate(ekf.trajectory), ate_filtered = ate(ekf.filtered_trajectory);
  const double ate_graph = ate(graph), ate_dr = ate(mg.dead_reckoning);
  std::cout << "EKF submaps: " << ekf.brief() << "\nATE RMSE (4-DOF aligned): EKF submap SLAM smoothed "
            << ate_smoothed << " m, filtered " << ate_filtered << " m; pose graph " << ate_graph
            << " m; dead reckoning " << ate_dr << " m\nwith a 10 s tentative timeout: " << ekf_10s.brief()
            << "; ATE smoothed " << ate(ekf_10s.trajectory) << " m, filtered "
            << ate(ekf_10s.filtered_trajectory) << " m\n";
  // Measured (docs/slam/submaps.md): EKF smoothed 0.95 m, filtered 1.63 m, 7 landmarks and 10 local
  // associations in 1 submap; pose graph 0.90 m; dead reckoning 1.37 m. With a 10 s timeout the EKF keeps
  // 2 landmarks (5 associations) and reaches 1.98 m smoothed, 2.02 m filtered. Asserted: the EKF
  // associates the revisits into landmarks, smoothing gains clearly over the filter (0.58 of it) and
  // beats the dead reckoning (0.69 of it); the graph beats the dead reckoning. The graph's 5 % lead over
  // the smoothed EKF is too small to assert either way.
  EXPECT_GE(ekf.landmarks.size(), 4u);
  EXPECT_GE(ekf.local_associations, 5u);
  EXPECT_LT(ate_smoothed, 0.75 * ate_filtered);
  EXPECT_LT(ate_smoothed, 0.8 * ate_dr);
  EXPECT_LT(ate_graph, 0.8 * ate_dr);
  EXPECT_GT(ekf.landmarks.size(), ekf_10s.landmarks.size());
}

}  // namespace
}  // namespace auvkit::tools
