// auv-sim end to end: the sample scenarios run and write what they promise, the output is byte-identical
// for the same scenario and seed, the sensor channels agree with the truth within their error models, and
// bad scenarios are refused with the file and JSON path named.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "auvkit/truth.pb.h"
#include "core/io.h"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/RawImage.pb.h"
#include "log/indexed_reader.h"
#include "msg/proto_io.h"
#include "testing/read_topic.h"
#include "testing/testing.h"

namespace auvkit {
namespace {

using testing::read_topic;
using testing::run_command;
using testing::shell_quote;

std::string sim() { return shell_quote(testing::tool_path("auv-sim")); }
std::string scenario(const std::string& name) {
  return (testing::source_dir() / "data-samples/scenarios" / (name + ".json")).string();
}
std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

Eigen::Vector3d vec(const foxglove::Vector3& v) { return {v.x(), v.y(), v.z()}; }
Eigen::Quaterniond quat(const foxglove::Quaternion& q) {
  return Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z());
}

class AuvSimRun : public ::testing::Test {
 protected:
  // One short run of the side-scan survey shared by the consistency tests (the simulation runs once).
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    const auto r = run_command(sim() + " " + shell_quote(scenario("lawnmower_sidescan")) +
                               " --duration 40 -q -o " + shell_quote((*dir_ / "survey.auv").string()));
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::filesystem::path file() { return *dir_ / "survey.auv"; }

  // The true pose at exactly `stamp` (the simulator writes one at every sensor time).
  static const NavState& truth_at(uint64_t stamp) {
    static std::map<uint64_t, NavState> by_stamp;
    if (by_stamp.empty()) {
      for (auto& s : read_topic<NavState>(file(), "/truth/pose")) by_stamp[s.stamp_ns()] = s;
    }
    auto it = by_stamp.find(stamp);
    EXPECT_NE(it, by_stamp.end()) << "no /truth/pose at " << stamp;
    return it->second;
  }
  static testing::TempDir* dir_;
};
testing::TempDir* AuvSimRun::dir_ = nullptr;

TEST_F(AuvSimRun, WritesEverySensorChannelAndTheTruth) {
  auto source = core::open_file_source(file().string());
  auto reader = log::IndexedReader::open(*source);
  std::map<std::string, uint64_t> counts;
  reader->read_messages({}, [&](const log::MessageView& v) { ++counts[v.channel->topic]; });
  // 40 s: rates from the scenario (and the sensors' defaults).
  EXPECT_EQ(counts["/nav/imu"], 4001u);
  EXPECT_EQ(counts["/nav/dvl"], 201u);
  EXPECT_EQ(counts["/nav/depth"], 401u);
  EXPECT_EQ(counts["/sonar/sss/sss"], 401u);
  EXPECT_EQ(counts["/truth/seen/sonar/sss/sss"], 401u);
  EXPECT_EQ(counts["/truth/objects"], 41u);
  EXPECT_EQ(counts["/truth/seabed"], 1u);
  EXPECT_EQ(counts["/plan/mission"], 1u);
  EXPECT_EQ(counts["/truth/pose"], 4001u);  // every sensor time (the IMU's 100 Hz includes all others)
  EXPECT_EQ(counts.count("/nav/fix"), 1u);  // USBL fixes (no GNSS: the vehicle stays submerged)
  std::map<std::string, std::string> mission;
  for (const auto& index : reader->metadata_indexes()) {
    auto record = reader->read_metadata(index);
    if (record.name == "auvkit.mission") mission = record.metadata;
  }
  EXPECT_EQ(mission["simulator"], "auv-sim");
  EXPECT_EQ(mission["seed"], "1");
}

TEST_F(AuvSimRun, DepthSensorReadsTheTrueDepthOfItsOrigin) {
  // Mounted 0.4 m aft and 0.1 m up of the body origin; noise 0.02 m (docs/sim/nav-sensors.md).
  const Eigen::Vector3d lever(-0.4, 0, -0.1);
  double sum = 0, sum2 = 0;
  int n = 0;
  for (const auto& d : read_topic<Depth>(file(), "/nav/depth")) {
    const auto& t = truth_at(d.stamp_ns());
    const double z = (quat(t.orientation()) * lever + vec(t.position_m())).z();
    const double e = d.depth_m() - z;
    sum += e;
    sum2 += e * e;
    ++n;
  }
  ASSERT_GT(n, 300);
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.02, 0.004);
}

TEST_F(AuvSimRun, DvlMeasuresTheTrueVelocityOverGround) {
  // DVL axes = body axes, 0.2 m forward, 0.3 m down: v_dvl = v_body + w x r.
  const Eigen::Vector3d lever(0.2, 0, 0.3);
  int locked = 0;
  double worst = 0;
  for (const auto& d : read_topic<DvlVelocity>(file(), "/nav/dvl")) {
    if (d.lock() != DvlVelocity::LOCK_BOTTOM || !d.velocity_valid()) continue;
    const auto& t = truth_at(d.stamp_ns());
    const Eigen::Vector3d expected =
        vec(t.velocity_body_mps()) + vec(t.angular_velocity_body_radps()).cross(lever);
    worst = std::max(worst, (vec(d.velocity_mps()) - expected).norm());
    ++locked;
  }
  EXPECT_GT(locked, 190);  // 8 m altitude: bottom lock throughout
  EXPECT_LT(worst, 0.03);  // 0.2 % of 1.5 m/s and 1 mm/s per beam: a 5-sigma bound on the solved velocity
}

TEST_F(AuvSimRun, SidescanBottomTrackIsTheTrueAltitude) {
  // The side-scan's own altitude (first return) against the truth: the seabed under the sonar, which
  // sits 0.6 m forward and 0.25 m down of the body origin. 8 m nominal altitude over a rough bed.
  int n = 0;
  double worst = 0;
  const auto alts = read_topic<Altitude>(file(), "/nav/altitude");
  std::map<uint64_t, double> alt_by_stamp;
  for (const auto& a : alts)
    if (a.valid()) alt_by_stamp[a.stamp_ns()] = a.altitude_m();
  for (const auto& p : read_topic<SidescanPing>(file(), "/sonar/sss/sss")) {
    ASSERT_EQ(p.channels_size(), 2);
    EXPECT_EQ(p.channels(0).side(), SidescanChannel::SIDE_PORT);
    EXPECT_EQ(p.channels(1).side(), SidescanChannel::SIDE_STARBOARD);
    auto it = alt_by_stamp.find(p.stamp_ns());
    if (it == alt_by_stamp.end() || !p.has_altitude_m()) continue;
    // The altimeter (0.5 m forward, 0.3 m down) and the sonar see nearly the same bed: within the
    // roughness and their 5 cm of mounting height difference.
    worst = std::max(worst, std::abs(p.altitude_m() - it->second));
    ++n;
  }
  EXPECT_GT(n, 150);
  EXPECT_LT(worst, 0.5);
}

TEST_F(AuvSimRun, SightingsNameTrueObjectsWithinTheSwath) {
  std::map<uint64_t, TruthObject> objects;
  for (const auto& snapshot : read_topic<TruthObjects>(file(), "/truth/objects"))
    for (const auto& o : snapshot.objects()) objects[o.id()] = o;
  ASSERT_GE(objects.size(), 15u);  // 7 placed + 8 random
  for (const auto& s : read_topic<Sightings>(file(), "/truth/seen/sonar/sss/sss")) {
    for (const auto& seen : s.sightings()) {
      ASSERT_TRUE(objects.count(seen.object_id())) << seen.object_id();
      // The centre may lie just beyond the 50 m swath while part of the object is inside it.
      EXPECT_LE(seen.range_m(), 50.0 + objects[seen.object_id()].radius_m() + 1.0);
      EXPECT_GE(seen.image().column_min(), 0.0);
      EXPECT_LE(seen.image().column_max(), 1999.0);
      EXPECT_LE(seen.image().channel(), 1u);
    }
  }
}

TEST(AuvSim, SameScenarioAndSeedGiveTheSameBytes) {
  testing::TempDir a, b;
  const std::string args = " " + shell_quote(scenario("fls_transit")) + " --duration 8 -q -o out.auv";
  ASSERT_EQ(run_command("cd " + shell_quote(a.path().string()) + " && " + sim() + args).exit_code, 0);
  ASSERT_EQ(run_command("cd " + shell_quote(b.path().string()) + " && " + sim() + args).exit_code, 0);
  ASSERT_EQ(
      run_command("cd " + shell_quote(b.path().string()) + " && " + sim() + args + " --seed 9 -o seed9.auv")
          .exit_code,
      0);
  const std::string first = slurp(a / "out.auv");
  ASSERT_GT(first.size(), 100000u);
  EXPECT_TRUE(first == slurp(b / "out.auv"));
  EXPECT_FALSE(first == slurp(b / "seed9.auv"));
}

TEST(AuvSim, EverySampleScenarioRuns) {
  testing::TempDir dir;
  const std::map<std::string, std::vector<std::string>> expected = {
      {"lawnmower_sidescan", {"/sonar/sss/sss", "/nav/dvl", "/truth/objects"}},
      {"fls_transit",
       {"/sonar/fls/fls", "/sonar/profile/obstacle", "/sonar/profile/sbes", "/truth/seen/sonar/fls/fls"}},
      {"hull_inspection",
       {"/sonar/profile/profiler", "/sonar/fls/fls", "/truth/mesh", "/nav/dvl", "/camera/camera/raw",
        "/camera/camera/calibration"}},
      {"stern_box", {"/sonar/fls/fls", "/truth/mesh"}},
  };
  for (const auto& [name, topics] : expected) {
    const auto r = run_command(sim() + " " + shell_quote(scenario(name)) + " --duration 5 --json -o " +
                               shell_quote((dir / (name + ".auv")).string()));
    ASSERT_EQ(r.exit_code, 0) << name << ": " << r.err;
    const auto summary = nlohmann::json::parse(r.out);
    for (const auto& t : topics) EXPECT_GT(summary["topics"].value(t, 0), 0) << name << " " << t;
    EXPECT_GT(summary["real_time_factor"].get<double>(), 0.0);
  }
}

TEST(AuvSim, DvlLocksOnTheHullDuringTheHullInspection) {
  testing::TempDir dir;
  ASSERT_EQ(run_command(sim() + " " + shell_quote(scenario("hull_inspection")) + " --duration 20 -q -o " +
                        shell_quote((dir / "hull.auv").string()))
                .exit_code,
            0);
  int hull = 0, total = 0;
  for (const auto& d : read_topic<DvlVelocity>(dir / "hull.auv", "/nav/dvl")) {
    hull += d.lock() == DvlVelocity::LOCK_HULL;
    ++total;
  }
  EXPECT_EQ(total, 101);
  EXPECT_GT(hull, 90);  // facing the hull at 1.5 m from the first strip's start
}

TEST(AuvSim, CameraSeesTheHullPlatesDuringTheHullInspection) {
  testing::TempDir dir;
  ASSERT_EQ(run_command(sim() + " " + shell_quote(scenario("hull_inspection")) + " --duration 10 -q -o " +
                        shell_quote((dir / "hull.auv").string()))
                .exit_code,
            0);
  const auto images = read_topic<foxglove::RawImage>(dir / "hull.auv", "/camera/camera/raw");
  const auto calibrations =
      read_topic<foxglove::CameraCalibration>(dir / "hull.auv", "/camera/camera/calibration");
  ASSERT_EQ(images.size(), 11u);  // 1 Hz over [0, 10] s
  ASSERT_EQ(calibrations.size(), images.size());
  for (std::size_t i = 0; i < images.size(); ++i) {
    const auto& im = images[i];
    ASSERT_EQ(im.width(), 240u);  // the scenario's portrait 240 x 320
    ASSERT_EQ(im.height(), 320u);
    ASSERT_EQ(im.data().size(), 240u * 320u);
    double sum = 0;
    for (unsigned char c : im.data()) sum += c;
    // Open water would be about 7 counts (docs/sim/camera.md); lamp-lit plate at ~1.4 m is ~100.
    EXPECT_GT(sum / im.data().size(), 40.0) << "frame " << i;
    EXPECT_EQ(calibrations[i].timestamp().seconds(), im.timestamp().seconds());
    ASSERT_EQ(calibrations[i].k_size(), 9);
    EXPECT_EQ(calibrations[i].k(0), 205.0);  // fx from the scenario
  }
}

TEST(AuvSim, BadScenariosAreRefusedNamingFileAndPath) {
  testing::TempDir dir;
  auto write = [&](const std::string& name, const std::string& text) {
    std::ofstream(dir / name) << text;
    return shell_quote((dir / name).string());
  };
  const std::string base =
      R"("world": {}, "vehicle": {}, "mission": {"type": "waypoints", "waypoints": [[0,0,5],[20,0,5]]})";
  auto typo = run_command(
      sim() + " " +
      write("typo.json", "{" + base + R"(, "sensors": [{"type": "dvl", "rate_hz": 5, "max_rang_m": 3}]})") +
      " -o " + shell_quote((dir / "x.auv").string()));
  EXPECT_EQ(typo.exit_code, 3);
  EXPECT_NE(typo.err.find("typo.json"), std::string::npos) << typo.err;
  EXPECT_NE(typo.err.find("sensors[0].max_rang_m"), std::string::npos) << typo.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.auv"));

  auto type =
      run_command(sim() + " " + write("type.json", "{" + base + R"(, "sensors": [{"type": "lidar"}]})") +
                  " -o " + shell_quote((dir / "x.auv").string()));
  EXPECT_EQ(type.exit_code, 3);
  EXPECT_NE(type.err.find("sensors[0].type: must be one of"), std::string::npos) << type.err;

  auto json = run_command(sim() + " " + write("bad.json", "{\"world\": ") + " -o " +
                          shell_quote((dir / "x.auv").string()));
  EXPECT_EQ(json.exit_code, 3);
  EXPECT_NE(json.err.find("bad.json"), std::string::npos) << json.err;

  auto missing = run_command(sim() + " " + shell_quote((dir / "nope.json").string()) + " -o " +
                             shell_quote((dir / "x.auv").string()));
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("nope.json"), std::string::npos) << missing.err;

  auto seed = run_command(sim() + " " + shell_quote(scenario("stern_box")) + " --seed -4 -o " +
                          shell_quote((dir / "x.auv").string()));
  EXPECT_EQ(seed.exit_code, 2);
}

TEST(AuvSim, ListsTheSensorTypesAndDocumentsEveryOptionAndType) {
  auto r = run_command(sim() + " --list-sensors --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto types = nlohmann::json::parse(r.out);
  std::string docs;
  for (const char* f :
       {"docs/tools/auv-sim.md", "docs/sim/nav-sensors.md", "docs/sim/sonar.md", "docs/sim/camera.md"})
    docs += slurp(testing::source_dir() / f);
  std::vector<std::string> names;
  for (const auto& t : types) {
    names.push_back(t["type"]);
    EXPECT_NE(docs.find("`" + names.back() + "`"), std::string::npos) << names.back() << " is not documented";
  }
  for (const char* t : {"dvl", "imu", "ahrs", "depth", "altimeter", "gnss", "usbl", "lbl", "fls", "sidescan",
                        "profiler", "echosounder", "obstacle", "camera"}) {
    EXPECT_NE(std::find(names.begin(), names.end(), t), names.end()) << t;
  }
  const std::string tool_doc = slurp(testing::source_dir() / "docs/tools/auv-sim.md");
  auto help = run_command(sim() + " --help-json");
  ASSERT_EQ(help.exit_code, 0);
  const auto options = nlohmann::json::parse(help.out)["options"];
  EXPECT_GE(options.size(), 7u);
  for (const auto& o : options) {
    const std::string flag = o["flag"];
    EXPECT_NE(tool_doc.find("`" + flag), std::string::npos) << "auv-sim " << flag << " is not in the docs";
  }
}

}  // namespace
}  // namespace auvkit

namespace auvkit {
namespace {

TEST(AuvSim, SidescanAsNativeXtfRoundTripsThroughTheDecoder) {
  testing::TempDir dir;
  const auto auv = dir / "survey.auv";
  const auto xtf = dir / "sss.xtf";
  const auto decoded = dir / "decoded.auv";
  auto r =
      run_command(sim() + " " + shell_quote(scenario("lawnmower_sidescan")) + " --duration 10 -q --xtf " +
                  shell_quote(xtf.string()) + " -o " + shell_quote(auv.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = run_command(shell_quote(testing::tool_path("sonar-decode")) + " " + shell_quote(xtf.string()) +
                  " --set xtf.sensor=sss -q -o " + shell_quote(decoded.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const auto original = read_topic<SidescanPing>(auv, "/sonar/sss/sss");
  const auto round_trip = read_topic<SidescanPing>(decoded, "/sonar/sss/sss");
  ASSERT_EQ(original.size(), 101u);
  ASSERT_EQ(round_trip.size(), original.size());
  for (std::size_t i = 0; i < original.size(); i += 25) {
    ASSERT_EQ(round_trip[i].channels_size(), 2);
    for (int c = 0; c < 2; ++c) {
      EXPECT_EQ(round_trip[i].channels(c).side(), original[i].channels(c).side());
      EXPECT_EQ(round_trip[i].channels(c).samples().data(), original[i].channels(c).samples().data());
      EXPECT_NEAR(round_trip[i].channels(c).slant_range_m(), original[i].channels(c).slant_range_m(), 1e-3);
    }
    // XTF keeps time to the hundredth of a second.
    EXPECT_LE(std::llabs(static_cast<long long>(round_trip[i].stamp_ns() - original[i].stamp_ns())),
              5000000LL);
  }
  // The ping headers carry the sonar's true depth: 0.25 m below the body origin, which holds 8 m altitude.
  const auto depths = read_topic<Depth>(decoded, "/nav/depth");
  ASSERT_EQ(depths.size(), original.size());
  for (std::size_t i = 0; i < depths.size(); i += 25) {
    const auto truth = read_topic<NavState>(auv, "/truth/pose");
    auto it = std::find_if(truth.begin(), truth.end(),
                           [&](const NavState& s) { return s.stamp_ns() == original[i].stamp_ns(); });
    ASSERT_NE(it, truth.end());
    const double z = (quat(it->orientation()) * Eigen::Vector3d(0.6, 0, 0.25) + vec(it->position_m())).z();
    EXPECT_NEAR(depths[i].depth_m(), z, 0.01);
  }
}

}  // namespace
}  // namespace auvkit
