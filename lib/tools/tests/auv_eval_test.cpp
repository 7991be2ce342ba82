// auv-eval end to end: the built binary on small .auv files with known answers (a trajectory with a known
// offset and rotation, detections with a known number of matches).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <nlohmann/json.hpp>
#include <regex>

#include "auvkit/detection.pb.h"
#include "auvkit/nav.pb.h"
#include "auvkit/track.pb.h"
#include "auvkit/truth.pb.h"
#include "core/io.h"
#include "log/mcap.h"
#include "msg/proto_io.h"
#include "testing/testing.h"

namespace auvkit::tools {
namespace {

using testing::run_command;
using testing::shell_quote;

constexpr uint64_t kSecond = 1'000'000'000ull;
constexpr double kPi = 3.14159265358979323846;

const std::string& auv_eval() {
  static const std::string path = testing::tool_path("auv-eval");
  return path;
}

void set_pose(::auvkit::NavState& m, uint64_t stamp, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  m.set_stamp_ns(stamp);
  m.set_frame_id("world");
  m.mutable_position_m()->set_x(p.x());
  m.mutable_position_m()->set_y(p.y());
  m.mutable_position_m()->set_z(p.z());
  m.mutable_orientation()->set_w(q.w());
  m.mutable_orientation()->set_x(q.x());
  m.mutable_orientation()->set_y(q.y());
  m.mutable_orientation()->set_z(q.z());
}

void add_detection(::auvkit::Detections& d, uint64_t id, const std::string& cls, double n, double e) {
  auto* x = d.add_detections();
  x->set_id(id);
  x->set_class_name(cls);
  x->set_score(0.9);
  x->mutable_position_m()->set_x(n);
  x->mutable_position_m()->set_y(e);
  x->mutable_position_m()->set_z(20.0);
}

// mission.auv: /truth/pose (10 Hz, 20 s, a curved 3-D path, heading along it), /nav/pose = truth + (3, 4, 0)
// at 5 Hz, /slam/pose = truth rotated by 30 degrees about down and shifted by (10, -5, 2);
// /truth/objects: 5 objects on a line 20 m apart; /detect/sss: 5 positioned detections (3 within 2 m of
// objects 1, 2, 4; one 3 m from object 5; one far from everything) and one without a position.
// truth.auv: /truth/pose and /truth/objects only; est.auv: /nav/pose and /detect/sss only.
class AuvEvalCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new testing::TempDir();
    write(path("mission.auv"), true, true);
    write(path("truth.auv"), true, false);
    write(path("est.auv"), false, true);
    write_tracks(path("tracks.auv"));
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string path(const std::string& name) { return (*dir_ / name).string(); }

  static void write(const std::string& file, bool with_truth, bool with_estimates) {
    auto sink = core::open_file_sink(file);
    {
      log::McapWriter mcap(*sink);
      msg::ProtoWriter out(mcap);
      const Eigen::Quaterniond q_slam(Eigen::AngleAxisd(kPi / 6, Eigen::Vector3d::UnitZ()));
      const Eigen::Vector3d t_slam(10, -5, 2);
      for (int i = 0; i <= 200; ++i) {
        const double t = 0.1 * i;
        const uint64_t stamp = 1'700'000'000 * kSecond + static_cast<uint64_t>(i) * kSecond / 10;
        const Eigen::Vector3d p(2 * t, 5 * std::sin(0.3 * t), 10 + 0.5 * std::cos(0.2 * t));
        const Eigen::Quaterniond q(
            Eigen::AngleAxisd(std::atan2(1.5 * std::cos(0.3 * t), 2.0), Eigen::Vector3d::UnitZ()));
        ::auvkit::NavState m;
        if (with_truth) {
          set_pose(m, stamp, p, q);
          out.write("/truth/pose", stamp, m);
        }
        if (with_estimates && i % 2 == 0) {
          set_pose(m, stamp, p + Eigen::Vector3d(3, 4, 0), q);
          out.write("/nav/pose", stamp, m);
        }
        if (with_truth && with_estimates) {
          set_pose(m, stamp, q_slam * p + t_slam, q_slam * q);
          out.write("/slam/pose", stamp, m);
        }
      }
      const uint64_t t0 = 1'700'000'000 * kSecond;
      if (with_truth) {
        ::auvkit::TruthObjects objects;
        objects.set_stamp_ns(t0);
        for (int k = 0; k < 5; ++k) {
          auto* o = objects.add_objects();
          o->set_id(static_cast<uint64_t>(k + 1));
          o->set_class_name(k < 3 ? "mine_like" : "rock");
          o->mutable_position_m()->set_x(20.0 * k);
          o->mutable_position_m()->set_y(0.0);
          o->mutable_position_m()->set_z(20.0);
        }
        out.write("/truth/objects", t0, objects);
      }
      if (with_estimates) {
        ::auvkit::Detections a;
        a.set_stamp_ns(t0 + kSecond);
        add_detection(a, 1, "mine_like", 0.5, 0.0);   // object 1 at 0.5 m
        add_detection(a, 2, "mine_like", 20.0, 1.0);  // object 2 at 1 m
        a.add_detections()->set_id(3);                // no world position: left out
        out.write("/detect/sss", t0 + kSecond, a);
        ::auvkit::Detections b;
        b.set_stamp_ns(t0 + 2 * kSecond);
        add_detection(b, 4, "rock", 60.0, -1.5);        // object 4 at 1.5 m
        add_detection(b, 5, "rock", 83.0, 0.0);         // object 5 at 3 m: outside 2 m, inside 4 m
        add_detection(b, 6, "mine_like", 100.0, 50.0);  // nothing near
        out.write("/detect/sss", t0 + 2 * kSecond, b);
      }
      mcap.close();
    }
    sink->commit();
  }

  // tracks.auv: objects 1 at (0, 0, 0) and 2 at (10, 0, 0), /truth/objects at 0, 1, 2 s; /track at the same
  // times: tracks 11 (0.5 m from object 1) and 12 (on object 2) in frames 0 and 1, plus a tentative track 15
  // far away in frame 0; in frame 2 object 1 is tracked by a new track 13 (an identity switch) and a
  // confirmed track 14 is far from everything (a false positive).
  static void write_tracks(const std::string& file) {
    auto sink = core::open_file_sink(file);
    {
      log::McapWriter mcap(*sink);
      msg::ProtoWriter out(mcap);
      auto add_track = [](::auvkit::Tracks& m, uint64_t id, double n, ::auvkit::Track::Status status) {
        auto* t = m.add_tracks();
        t->set_id(id);
        t->set_status(status);
        t->mutable_position_m()->set_x(n);
      };
      for (int k = 0; k < 3; ++k) {
        const uint64_t stamp = 1'700'000'000 * kSecond + static_cast<uint64_t>(k) * kSecond;
        ::auvkit::TruthObjects objects;
        objects.set_stamp_ns(stamp);
        for (int i = 0; i < 2; ++i) {
          auto* o = objects.add_objects();
          o->set_id(static_cast<uint64_t>(i + 1));
          o->mutable_position_m()->set_x(10.0 * i);
        }
        out.write("/truth/objects", stamp, objects);
        ::auvkit::Tracks tracks;
        tracks.set_stamp_ns(stamp);
        add_track(tracks, k < 2 ? 11 : 13, 0.5, ::auvkit::Track::STATUS_CONFIRMED);
        add_track(tracks, 12, 10.0, ::auvkit::Track::STATUS_CONFIRMED);
        if (k == 0) add_track(tracks, 15, 30.0, ::auvkit::Track::STATUS_TENTATIVE);
        if (k == 2) add_track(tracks, 14, 50.0, ::auvkit::Track::STATUS_CONFIRMED);
        out.write("/track", stamp, tracks);
      }
      mcap.close();
    }
    sink->commit();
  }

  // Runs auv-eval with `args`; parses standard output as JSON when the run succeeded.
  static nlohmann::json run_json(const std::string& args, int expected_exit = 0) {
    const auto r = run_command(shell_quote(auv_eval()) + " " + args + " --json");
    EXPECT_EQ(r.exit_code, expected_exit) << args << "\n" << r.err;
    if (r.exit_code != 0) return {};
    return nlohmann::json::parse(r.out);
  }

  static testing::TempDir* dir_;
};
testing::TempDir* AuvEvalCli::dir_ = nullptr;

TEST_F(AuvEvalCli, TrajectoryWithoutAlignmentReportsTheKnownOffset) {
  const auto j = run_json("trajectory " + shell_quote(path("mission.auv")) + " --align none");
  ASSERT_TRUE(j.is_object());
  const auto& r = j["result"];
  EXPECT_EQ(r["estimate_poses"], 101);
  EXPECT_EQ(r["truth_poses"], 201);
  EXPECT_EQ(r["associated"], 101);
  EXPECT_NEAR(r["ate"]["translation_m"]["rmse"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(r["ate"]["translation_m"]["max"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(r["ate"]["horizontal_m"]["rmse"].get<double>(), 5.0, 1e-9);
  EXPECT_NEAR(r["ate"]["vertical_m"]["max"].get<double>(), 0.0, 1e-9);
  EXPECT_NEAR(r["ate"]["rotation_rad"]["max"].get<double>(), 0.0, 1e-9);
  // A constant offset has no relative error.
  ASSERT_EQ(r["rpe"].size(), 1u);
  EXPECT_NEAR(r["rpe"][0]["translation_m"]["max"].get<double>(), 0.0, 1e-9);
  EXPECT_EQ(j["exit_code"], 0);
}

TEST_F(AuvEvalCli, TrajectorySe3AlignmentRemovesAKnownRigidTransform) {
  for (const std::string topic : {"/nav/pose", "/slam/pose"}) {
    const auto j = run_json("trajectory " + shell_quote(path("mission.auv")) + " --topic " + topic +
                            " --align se3 --rpe-delta 1s,10m");
    ASSERT_TRUE(j.is_object()) << topic;
    const auto& ate = j["result"]["ate"];
    EXPECT_EQ(ate["alignment"], "se3");
    EXPECT_LT(ate["translation_m"]["rmse"].get<double>(), 1e-6) << topic;
    EXPECT_LT(ate["rotation_rad"]["max"].get<double>(), 1e-6) << topic;
    ASSERT_EQ(j["result"]["rpe"].size(), 2u);
  }
  // Without alignment the rotated estimate is far off.
  const auto j = run_json("trajectory " + shell_quote(path("mission.auv")) + " --topic /slam/pose");
  ASSERT_TRUE(j.is_object());
  EXPECT_GT(j["result"]["ate"]["translation_m"]["rmse"].get<double>(), 5.0);
  EXPECT_NEAR(j["result"]["ate"]["rotation_rad"]["max"].get<double>(), kPi / 6, 1e-9);
}

TEST_F(AuvEvalCli, TrajectoryReadsTheTruthFromASecondFile) {
  const auto j =
      run_json("trajectory " + shell_quote(path("est.auv")) + " " + shell_quote(path("truth.auv")));
  ASSERT_TRUE(j.is_object());
  EXPECT_EQ(j["result"]["associated"], 101);
  EXPECT_NEAR(j["result"]["ate"]["translation_m"]["rmse"].get<double>(), 5.0, 1e-9);
  // est.auv alone has no truth: exit 3.
  run_json("trajectory " + shell_quote(path("est.auv")), 3);
}

TEST_F(AuvEvalCli, TrajectoryPrintsATableWithoutJson) {
  const auto r = run_command(shell_quote(auv_eval()) + " trajectory " + shell_quote(path("mission.auv")));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("rmse"), std::string::npos) << r.out;
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(ate\.translation\.rmse +5 m)"))) << r.out;
  EXPECT_EQ(r.out.find('{'), std::string::npos) << r.out;
}

TEST_F(AuvEvalCli, DetectionsCountTheKnownMatches) {
  const auto j = run_json("detections " + shell_quote(path("mission.auv")) + " --radius 2");
  ASSERT_TRUE(j.is_object());
  const auto& o = j["result"]["overall"];
  EXPECT_EQ(o["truths"], 5);
  EXPECT_EQ(o["detections"], 5);
  EXPECT_EQ(o["true_positives"], 3);
  EXPECT_EQ(o["false_positives"], 2);
  EXPECT_EQ(o["false_negatives"], 2);
  EXPECT_NEAR(o["precision"].get<double>(), 3.0 / 5.0, 1e-12);
  EXPECT_NEAR(o["recall"].get<double>(), 3.0 / 5.0, 1e-12);
  EXPECT_NEAR(j["result"]["localization_m"]["max"].get<double>(), 1.5, 1e-9);
  // Per class: mine_like 2 of 3 found with 3 detections, rock 1 of 2 with 2.
  ASSERT_EQ(j["result"]["classes"].size(), 2u);
  EXPECT_EQ(j["result"]["classes"][0]["class"], "mine_like");
  EXPECT_NEAR(j["result"]["classes"][0]["counts"]["recall"].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(j["result"]["classes"][1]["counts"]["precision"].get<double>(), 0.5, 1e-12);
}

TEST_F(AuvEvalCli, DetectionsWiderRadiusMatchesOneMore) {
  const auto j = run_json("detections " + shell_quote(path("est.auv")) + " " +
                          shell_quote(path("truth.auv")) + " --radius 4");
  ASSERT_TRUE(j.is_object());
  const auto& o = j["result"]["overall"];
  EXPECT_EQ(o["true_positives"], 4);
  EXPECT_NEAR(o["precision"].get<double>(), 0.8, 1e-12);
  EXPECT_NEAR(o["recall"].get<double>(), 0.8, 1e-12);
}

TEST_F(AuvEvalCli, DetectionsPerClassCanBeTurnedOff) {
  const auto j = run_json("detections " + shell_quote(path("mission.auv")) + " --per-class=false");
  ASSERT_TRUE(j.is_object());
  EXPECT_TRUE(j["result"]["classes"].empty()) << j["result"]["classes"].dump();
  EXPECT_EQ(j["result"]["overall"]["true_positives"], 3);
}

TEST_F(AuvEvalCli, TrackingCountsTheKnownSwitchAndFalsePositive) {
  const auto j = run_json("tracking " + shell_quote(path("tracks.auv")) + " --gate 2 --cutoff 5");
  ASSERT_TRUE(j.is_object());
  const auto& mot = j["result"]["clear_mot"];
  EXPECT_EQ(mot["frames"], 3);
  EXPECT_EQ(mot["truth_instances"], 6);
  EXPECT_EQ(mot["matches"], 6);
  EXPECT_EQ(mot["misses"], 0);
  EXPECT_EQ(mot["false_positives"], 1);
  EXPECT_EQ(mot["id_switches"], 1);
  // MOTA = 1 - (0 + 1 + 1) / 6; MOTP = 3 * 0.5 / 6.
  EXPECT_NEAR(mot["mota"].get<double>(), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(mot["motp_m"].get<double>(), 0.25, 1e-12);
  // OSPA (c = 5, p = 1): 0.5 / 2 in frames 0 and 1, (0.5 + 5) / 3 in frame 2.
  EXPECT_NEAR(j["result"]["ospa"]["mean"].get<double>(), (0.25 + 0.25 + 5.5 / 3.0) / 3.0, 1e-12);
  // Tentative tracks count only with --all-statuses: one more false positive.
  const auto all = run_json("tracking " + shell_quote(path("tracks.auv")) + " --all-statuses");
  ASSERT_TRUE(all.is_object());
  EXPECT_EQ(all["result"]["clear_mot"]["false_positives"], 2);
  EXPECT_NEAR(all["result"]["clear_mot"]["mota"].get<double>(), 0.5, 1e-12);
  // No tracks in mission.auv: exit 3.
  run_json("tracking " + shell_quote(path("mission.auv")), 3);
}

TEST_F(AuvEvalCli, BadOptionsExitTwo) {
  const std::string f = shell_quote(path("mission.auv"));
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " trajectory " + f + " --align bogus").exit_code, 2);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " trajectory " + f + " --rpe-delta 5x").exit_code, 2);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " trajectory " + f + " --no-such-flag").exit_code, 2);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " detections " + f + " --radius -1").exit_code, 2);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " detections " + f + " --min-score abc").exit_code, 2);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " tracking " + f + " --order 0.5").exit_code, 2);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " nosuchcommand " + f).exit_code, 2);
}

TEST_F(AuvEvalCli, MissingFileOrTopicExitsThree) {
  const std::string f = shell_quote(path("mission.auv"));
  const auto missing =
      run_command(shell_quote(auv_eval()) + " trajectory " + shell_quote(path("absent.auv")));
  EXPECT_EQ(missing.exit_code, 3);
  EXPECT_NE(missing.err.find("absent.auv"), std::string::npos) << missing.err;
  const auto no_topic = run_command(shell_quote(auv_eval()) + " trajectory " + f + " --topic /nav/none");
  EXPECT_EQ(no_topic.exit_code, 3);
  EXPECT_NE(no_topic.err.find("/nav/none"), std::string::npos) << no_topic.err;
  // A topic with messages of another type.
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " trajectory " + f + " --topic /truth/objects").exit_code,
            3);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " detections " + f + " --topic '^/nav/'").exit_code, 3);
  EXPECT_EQ(run_command(shell_quote(auv_eval()) + " detections " + shell_quote(path("est.auv"))).exit_code,
            3);
}

TEST_F(AuvEvalCli, HelpListsCommandsAndOptions) {
  const auto top = run_command(shell_quote(auv_eval()) + " --help");
  EXPECT_EQ(top.exit_code, 0);
  EXPECT_NE(top.out.find("trajectory"), std::string::npos) << top.out;
  EXPECT_NE(top.out.find("detections"), std::string::npos) << top.out;
  EXPECT_NE(top.out.find("tracking"), std::string::npos) << top.out;
  const auto traj = run_command(shell_quote(auv_eval()) + " trajectory --help");
  EXPECT_EQ(traj.exit_code, 0);
  for (const char* flag : {"--topic", "--truth-topic", "--align", "--rpe-delta"})
    EXPECT_NE(traj.out.find(flag), std::string::npos) << flag;
  const auto det = run_command(shell_quote(auv_eval()) + " detections --help");
  EXPECT_EQ(det.exit_code, 0);
  for (const char* flag : {"--radius", "--truth-topic", "--min-score", "--per-class"})
    EXPECT_NE(det.out.find(flag), std::string::npos) << flag;
}

}  // namespace
}  // namespace auvkit::tools
