// run_stage: pass-through, drop rules, emitted messages and metadata, over a realistic sample mission.
#include <gtest/gtest.h>

#include <map>

#include "auvkit/nav.pb.h"
#include "core/io.h"
#include "log/mcap.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "testing/sample_log.h"
#include "testing/testing.h"
#include "tools/stage.h"

namespace auvkit::tools {
namespace {

// Emits an altitude for every depth reading, as a detector emits detections for the pings it reads:
// altitude = seabed depth (30 m in the sample) - vehicle depth.
class DepthToAltitude final : public Stage {
 public:
  bool consumes(const log::Channel& channel, const log::Schema*) const override { return channel.topic == "/nav/depth"; }
  void on_message(const log::MessageView& m, Emit& emit) override {
    auvkit::Depth d;
    ASSERT_TRUE(msg::parse(m, d));
    auvkit::Altitude a;
    a.set_stamp_ns(d.stamp_ns());
    a.set_altitude_m(30.0 - d.depth_m());
    emit.write("/nav/altitude", m.log_time, a);
    ++seen;
  }
  void finish(Emit&) override { finished = true; }
  void on_metadata(const log::Metadata& md) override {
    if (md.name == msg::kMissionRecord) mission_seen_before_messages = seen == 0;
  }
  int seen = 0;
  bool finished = false;
  bool mission_seen_before_messages = false;
};

std::map<std::string, uint64_t> counts_by_topic(const std::string& path) {
  auto src = core::open_file_source(path);
  log::StreamReader reader(*src);
  std::map<std::string, uint64_t> n;
  log::MessageView m;
  while (reader.next_message(m)) ++n[m.channel->topic];
  EXPECT_FALSE(reader.damage());
  return n;
}

class StageRun : public ::testing::Test {
 protected:
  void SetUp() override {
    input_ = (dir_ / "in.auv").string();
    testing::SampleLogOptions o;
    o.duration_s = 20;
    o.samples_per_channel = 256;
    o.writer.chunk_size = 16 << 10;  // many chunks: damage in the middle leaves whole chunks before it
    auto sink = core::open_file_sink(input_);
    counts_ = testing::write_sample_log(*sink, o);
    sink->commit();
  }
  core::RunSummary run(std::vector<std::string> args, DepthToAltitude& stage) {
    core::ToolSpec spec;
    spec.name = "toy-stage";
    add_stage_options(spec.options);
    core::Invocation inv(spec.options);
    args.push_back(input_);
    args.push_back("-o");
    args.push_back(output());
    EXPECT_TRUE(core::parse_command_line(spec, args, inv));
    core::RunSummary summary("toy-stage");
    run_stage(inv, stage, summary);
    return summary;
  }
  std::string output() const { return (dir_ / "out.auv").string(); }
  testing::TempDir dir_;
  std::string input_;
  testing::SampleLogCounts counts_;
};

TEST_F(StageRun, PassesEverythingThroughAndAddsWhatTheStageEmits) {
  DepthToAltitude stage;
  auto summary = run({}, stage);
  EXPECT_TRUE(stage.finished);
  EXPECT_TRUE(stage.mission_seen_before_messages);
  auto n = counts_by_topic(output());
  EXPECT_EQ(n["/sonar/sss/port_stbd"], counts_.pings);
  EXPECT_EQ(n["/nav/depth"], counts_.depths);
  EXPECT_EQ(n["/nav/fix"], counts_.fixes);
  EXPECT_EQ(n["/nav/altitude"], counts_.depths);
  EXPECT_EQ(summary.get("emitted"), counts_.depths);
  EXPECT_EQ(summary.get("passed_through"), counts_.messages());
  // The emitted altitude is the sample's: 10 +- 2 m.
  auto src = core::open_file_source(output());
  log::StreamReader reader(*src);
  log::MessageView m;
  int checked = 0;
  while (reader.next_message(m)) {
    auvkit::Altitude a;
    if (!msg::parse(m, a)) continue;
    EXPECT_NEAR(a.altitude_m(), 10.0, 2.1);
    ++checked;
  }
  EXPECT_EQ(checked, static_cast<int>(counts_.depths));
  // Metadata carried over, with this run's provenance after it.
  std::vector<std::string> names;
  for (const auto& md : reader.metadata()) names.push_back(md.name);
  EXPECT_NE(std::find(names.begin(), names.end(), "auvkit.mission"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "auvkit.provenance.0"), names.end());
}

TEST_F(StageRun, DropRulesRemoveChannelsButTheStageStillReadsThem) {
  DepthToAltitude stage;
  run({"--drop", "^/sonar/", "--drop-consumed"}, stage);
  auto n = counts_by_topic(output());
  EXPECT_EQ(n.count("/sonar/sss/port_stbd"), 0u);
  EXPECT_EQ(n.count("/nav/depth"), 0u);
  EXPECT_EQ(n["/nav/fix"], counts_.fixes);
  EXPECT_EQ(n["/nav/altitude"], counts_.depths);
  EXPECT_EQ(stage.seen, static_cast<int>(counts_.depths));
}

TEST_F(StageRun, PassThroughNoneWritesOnlyTheStagesOwnMessages) {
  DepthToAltitude stage;
  run({"--pass-through", "none"}, stage);
  auto n = counts_by_topic(output());
  EXPECT_EQ(n.size(), 1u);
  EXPECT_EQ(n["/nav/altitude"], counts_.depths);
}

TEST_F(StageRun, DamagedInputIsProcessedUpToTheDamageAndReported) {
  auto bytes = core::read_file(input_);
  core::write_file_atomic(input_, std::span(bytes).first(bytes.size() / 2));
  DepthToAltitude stage;
  auto summary = run({}, stage);
  EXPECT_EQ(summary.exit_code(), core::ExitCode::kSkippedRecords);
  EXPECT_GT(stage.seen, 0);
  EXPECT_LT(stage.seen, static_cast<int>(counts_.depths));
  auto n = counts_by_topic(output());
  EXPECT_EQ(n["/nav/altitude"], static_cast<uint64_t>(stage.seen));
}

}  // namespace
}  // namespace auvkit::tools
