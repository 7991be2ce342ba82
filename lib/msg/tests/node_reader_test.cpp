// Writes .auv files with ProtoWriter — every schema with every field set, plus a realistic mission
// stream — in every compression mode, to a file and through a pipe, and checks them with an independent
// reader: tests/node/mcap_check.mjs (@mcap/core + protobufjs). Skips when node or tests/node/node_modules
// is absent (`npm ci --prefix tests/node` installs it).
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <ostream>
#include <string>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "core/error.h"
#include "core/io.h"
#include "core/sha256.h"
#include "fill.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/LocationFix.pb.h"
#include "log/stream_reader.h"
#include "log/writer.h"
#include "msg/catalog.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "msg/samples.h"
#include "msg/stamp.h"
#include "testing/testing.h"

namespace auvkit::msg {
namespace {
namespace gp = google::protobuf;
namespace fs = std::filesystem;

constexpr uint64_t kStart = 1'700'000'000'000'000'000;  // 2023-11-14T22:13:20Z

// A sink writing into a real pipe: `cat` copies it to a file. Like a tool's standard output in
// `tool | cat > file`, it cannot seek.
class PipeSink final : public core::ByteSink {
 public:
  explicit PipeSink(const fs::path& path) : pipe_(popen(("cat > '" + path.string() + "'").c_str(), "w")) {
    if (!pipe_) throw core::OutputError("popen failed");
  }
  ~PipeSink() override { finish(); }
  void write(const void* data, size_t size) override {
    if (std::fwrite(data, 1, size, pipe_) != size) throw core::OutputError("pipe write failed");
    position_ += size;
  }
  void flush() override { std::fflush(pipe_); }
  uint64_t position() const override { return position_; }
  std::string name() const override { return "<pipe>"; }
  // Waits for `cat` to finish writing the file; true when it succeeded.
  bool finish() {
    if (!pipe_) return true;
    const int status = pclose(pipe_);
    pipe_ = nullptr;
    return status == 0;
  }

 private:
  FILE* pipe_;
  uint64_t position_ = 0;
};

struct TopicExpectation {
  std::string schema;
  uint64_t count = 0;
  uint64_t bytes = 0;
  core::Sha256 sha;
};

struct Expected {
  std::map<std::string, TopicExpectation> topics;
  std::map<std::string, std::string> schema_of_topic;
  uint64_t messages = 0;
  std::vector<std::string> metadata;
  std::string attachment_sha256;
};

// Writes through ProtoWriter and records what a reader must find.
class RecordingWriter {
 public:
  RecordingWriter(log::McapWriter& mcap, Expected& expected) : out_(mcap), expected_(expected) {}
  void write(const std::string& topic, uint64_t t, const gp::Message& m) {
    out_.write(topic, t, m);
    const std::string bytes = m.SerializeAsString();
    auto& e = expected_.topics[topic];
    e.schema = m.GetDescriptor()->full_name();
    e.count++;
    e.bytes += bytes.size();
    e.sha.update(bytes.data(), bytes.size());
    expected_.messages++;
  }

 private:
  ProtoWriter out_;
  Expected& expected_;
};

auvkit::SidescanPing sidescan_ping(uint64_t n, uint64_t t) {
  auvkit::SidescanPing p;
  p.set_stamp_ns(t);
  p.set_frame_id("sss");
  p.set_sensor("klein3000");
  p.set_ping_number(n);
  p.set_sound_speed_mps(1492.5);
  p.set_altitude_m(8.0 + 0.01 * double(n));
  std::vector<uint16_t> samples(4096);
  for (auto side : {auvkit::SidescanChannel::SIDE_PORT, auvkit::SidescanChannel::SIDE_STARBOARD}) {
    auto* c = p.add_channels();
    c->set_side(side);
    c->set_channel_index(side == auvkit::SidescanChannel::SIDE_PORT ? 0 : 1);
    c->set_frequency_hz(100e3);
    c->set_sample_rate_hz(4096 * 1492.5 / (2 * 75.0));
    c->set_slant_range_m(75.0);
    c->set_gain_db(12);
    c->set_beam_width_horizontal_rad(0.0122);
    c->set_beam_width_vertical_rad(0.698);
    c->set_depression_angle_rad(0.2618);
    // Speckled echo with a seabed return after the water column.
    for (size_t i = 0; i < samples.size(); ++i) {
      samples[i] =
          uint16_t(i < 400 ? 50 + (i * 7 + n) % 30 : 8000 + ((i * 2654435761u + n * 40503u) >> 20) % 4000);
    }
    set_samples<uint16_t>(*c->mutable_samples(), samples);
  }
  return p;
}

auvkit::ImagingPing imaging_ping(uint64_t n, uint64_t t) {
  auvkit::ImagingPing p;
  p.set_stamp_ns(t);
  p.set_frame_id("oculus");
  p.set_sensor("oculus_m750d");
  p.set_ping_number(n);
  p.set_frequency_hz(750e3);
  p.set_sound_speed_mps(1490);
  const uint32_t beams = 256, ranges = 300;
  p.set_beam_count(beams);
  p.set_range_count(ranges);
  for (uint32_t b = 0; b < beams; ++b) p.add_beam_angles_rad(-1.1345 + 2.269 * b / (beams - 1));
  p.set_start_range_m(0.1);
  p.set_range_resolution_m(0.1);
  p.set_beam_width_horizontal_rad(0.0175);
  p.set_beam_width_vertical_rad(0.349);
  std::vector<uint8_t> img(beams * ranges);
  for (uint32_t r = 0; r < ranges; ++r) {
    p.add_row_gains(1.0 + r / 100.0);
    for (uint32_t b = 0; b < beams; ++b) img[r * beams + b] = uint8_t((r * 13 + b * 7 + n) % 251);
  }
  set_samples<uint8_t>(*p.mutable_samples(), img);
  return p;
}

auvkit::DvlVelocity dvl(uint64_t t) {
  auvkit::DvlVelocity d;
  d.set_stamp_ns(t);
  d.set_frame_id("dvl");
  d.set_sensor("a50");
  d.set_lock(auvkit::DvlVelocity::LOCK_BOTTOM);
  d.mutable_velocity_mps()->set_x(1.5);
  d.mutable_velocity_mps()->set_y(-0.02);
  d.set_velocity_valid(true);
  d.set_figure_of_merit_mps(0.003);
  d.set_altitude_m(8.1);
  for (uint32_t i = 0; i < 4; ++i) {
    auto* b = d.add_beams();
    b->set_id(i);
    b->set_velocity_mps(0.3 * (i % 2 ? 1 : -1));
    b->set_range_m(9.3 + 0.1 * i);
    b->set_valid(true);
    b->mutable_direction()->set_z(0.9063);
  }
  return d;
}

// A realistic 10-second mission stream (side-scan 10 Hz, FLS 5 Hz, DVL 5 Hz, depth 10 Hz, transforms and
// fixes), then every schema with every field set, three messages each.
Expected write_mission(core::ByteSink& sink, log::Compression compression) {
  Expected expected;
  log::WriterOptions options;
  options.compression = compression;
  options.chunk_size = 256 << 10;  // several chunks
  log::McapWriter mcap(sink, options);
  RecordingWriter out(mcap, expected);

  MissionMetadata mission;
  mission.origin_lat_deg = 63.43;
  mission.origin_lon_deg = 10.39;
  mission.vehicle = "test-auv";
  SensorMounting mount;
  mount.sensor = "klein3000";
  mount.frame_id = "sss";
  mount.z_m = 0.3;
  Provenance prov;
  prov.tool = "msg_tests";
  prov.version = "0.1.0";
  prov.arguments = {"--seed", "1"};
  FileMetadata meta;
  meta.mission = mission;
  meta.mountings.push_back(mount);
  meta.provenance.push_back(prov);
  meta.write(mcap);
  expected.metadata = {"auvkit.mission", "auvkit.mounting.klein3000", "auvkit.provenance.0"};

  const std::string ply = "ply\nformat ascii 1.0\nelement vertex 0\nend_header\n";
  mcap.write_attachment("mesh/empty.ply", "application/ply", kStart, kStart,
                        std::as_bytes(std::span(ply.data(), ply.size())));
  expected.attachment_sha256 = core::sha256_hex(ply.data(), ply.size());

  for (uint64_t k = 0; k < 100; ++k) {
    const uint64_t t = kStart + k * 100'000'000;
    out.write("/sonar/sss/klein3000", t, sidescan_ping(k, t));
    auvkit::Depth depth;
    depth.set_stamp_ns(t);
    depth.set_frame_id("depth");
    depth.set_sensor("keller");
    depth.set_depth_m(20.0 + 0.01 * double(k));
    depth.set_pressure_pa(101325.0 + 1e4 * depth.depth_m());
    out.write("/nav/depth", t, depth);
    if (k % 2 == 0) {
      out.write("/sonar/fls/oculus_m750d", t, imaging_ping(k / 2, t));
      out.write("/nav/dvl", t, dvl(t));
      foxglove::FrameTransforms tf;
      auto* tr = tf.add_transforms();
      set_timestamp(*tr->mutable_timestamp(), t);
      tr->set_parent_frame_id("world");
      tr->set_child_frame_id("body");
      tr->mutable_translation()->set_x(0.15 * double(k));
      tr->mutable_rotation()->set_w(1);
      out.write("/tf", t, tf);
    }
    if (k % 10 == 0) {
      foxglove::LocationFix fix;
      set_timestamp(*fix.mutable_timestamp(), t);
      fix.set_frame_id("gnss");
      fix.set_latitude(63.43 + 1e-6 * double(k));
      fix.set_longitude(10.39);
      fix.set_heading(0.5);
      out.write("/nav/location", t, fix);
    }
  }
  for (const auto* type : all_schemas()) {
    for (uint32_t seed = 1; seed <= 3; ++seed) {
      std::unique_ptr<gp::Message> m(gp::MessageFactory::generated_factory()->GetPrototype(type)->New());
      testing::fill_all_fields(*m, seed);
      out.write("/all/" + type->full_name(), kStart + 10'000'000'000 + seed, *m);
    }
  }
  mcap.close();
  return expected;
}

std::string compression_label(log::Compression c) {
  return c == log::Compression::kNone ? "none" : std::string(log::compression_name(c));
}

fs::path write_file(const fs::path& path, log::Compression c, bool via_pipe, Expected& expected) {
  if (via_pipe) {
    PipeSink sink(path);
    expected = write_mission(sink, c);
    EXPECT_TRUE(sink.finish());
  } else {
    auto sink = core::open_file_sink(path.string());
    expected = write_mission(*sink, c);
    sink->commit();
  }
  return path;
}

// Runs the Node checker; empty json when it cannot run (the test then skips).
nlohmann::json run_node_check(const fs::path& file, std::string& skip_reason) {
  const fs::path node_dir = ::auvkit::testing::source_dir() / "tests" / "node";
  if (std::system("command -v node > /dev/null 2>&1") != 0) {
    skip_reason = "node is not installed";
    return {};
  }
  if (!fs::exists(node_dir / "node_modules" / "@mcap" / "core")) {
    skip_reason = "tests/node/node_modules absent: run `npm ci --prefix tests/node`";
    return {};
  }
  const std::string cmd =
      "node '" + (node_dir / "mcap_check.mjs").string() + "' '" + file.string() + "' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  std::string text;
  char buf[65536];
  for (size_t n; (n = std::fread(buf, 1, sizeof buf, p)) > 0;) text.append(buf, n);
  const int status = pclose(p);
  EXPECT_EQ(status, 0) << text;
  auto json = nlohmann::json::parse(text, nullptr, false);
  EXPECT_FALSE(json.is_discarded()) << text;
  return json.is_discarded() ? nlohmann::json{} : json;
}

struct Mode {
  log::Compression compression;
  bool via_pipe;
};

void PrintTo(const Mode& m, std::ostream* os) {
  *os << compression_label(m.compression) << (m.via_pipe ? " through a pipe" : " to a file");
}

class NodeReader : public ::testing::TestWithParam<Mode> {};

TEST_P(NodeReader, SeesTheSameSchemasChannelsMessagesAndDecodesEveryOne) {
  ::auvkit::testing::TempDir dir;
  Expected expected;
  const auto file = write_file(dir / "mission.auv", GetParam().compression, GetParam().via_pipe, expected);
  std::string skip;
  const auto r = run_node_check(file, skip);
  if (!skip.empty()) GTEST_SKIP() << skip;
  ASSERT_FALSE(r.is_null());

  EXPECT_TRUE(r["valid"].get<bool>());
  EXPECT_TRUE(r["errors"].empty()) << r["errors"].dump();
  EXPECT_EQ(r["header"]["library"], "auvkit");
  EXPECT_EQ(r["messages"].get<uint64_t>(), expected.messages);
  EXPECT_EQ(r["decodeErrors"].get<uint64_t>(), 0u);
  EXPECT_EQ(r["reencodeMismatches"].get<uint64_t>(), 0u);
  EXPECT_GT(r["chunks"].get<uint64_t>(), 3u);
  EXPECT_TRUE(r["dataSectionCrc"]["ok"].get<bool>()) << r["dataSectionCrc"].dump();

  // One schema per type, protobuf-encoded; one channel per topic, pointing at its type's schema.
  std::map<int, std::string> schema_names;
  for (const auto& s : r["schemas"]) {
    EXPECT_EQ(s["encoding"], "protobuf");
    schema_names[s["id"].get<int>()] = s["name"];
  }
  EXPECT_EQ(schema_names.size(), all_schemas().size());
  ASSERT_EQ(r["channels"].size(), expected.topics.size());
  for (const auto& c : r["channels"]) {
    const std::string topic = c["topic"];
    ASSERT_TRUE(expected.topics.count(topic)) << topic;
    EXPECT_EQ(c["messageEncoding"], "protobuf");
    EXPECT_EQ(schema_names[c["schemaId"].get<int>()], expected.topics[topic].schema) << topic;
  }

  for (auto& [topic, e] : expected.topics) {
    SCOPED_TRACE(topic);
    const auto& t = r["topics"][topic];
    ASSERT_TRUE(t.is_object());
    EXPECT_EQ(t["count"].get<uint64_t>(), e.count);
    EXPECT_EQ(t["bytes"].get<uint64_t>(), e.bytes);
    EXPECT_EQ(t["sha256"].get<std::string>(), e.sha.hex_digest());
    EXPECT_EQ(t["schema"], e.schema);
    EXPECT_EQ(t["decodeErrors"].get<uint64_t>(), 0u);
    EXPECT_EQ(r["indexed"]["topics"][topic].get<uint64_t>(), e.count);
  }

  ASSERT_FALSE(r["indexed"].contains("error")) << r["indexed"].dump();
  EXPECT_EQ(r["indexed"]["messages"].get<uint64_t>(), expected.messages);
  EXPECT_EQ(r["indexed"]["chunkIndexes"].get<uint64_t>(), r["chunks"].get<uint64_t>());
  EXPECT_EQ(r["indexed"]["metadataIndexes"].get<uint64_t>(), expected.metadata.size());
  EXPECT_EQ(r["indexed"]["attachmentIndexes"].get<uint64_t>(), 1u);

  std::vector<std::string> metadata;
  for (const auto& m : r["metadata"]) metadata.push_back(m["name"]);
  EXPECT_EQ(metadata, expected.metadata);
  EXPECT_EQ(r["metadata"][0]["metadata"]["origin_lat_deg"], "63.43");
  ASSERT_EQ(r["attachments"].size(), 1u);
  EXPECT_EQ(r["attachments"][0]["sha256"], expected.attachment_sha256);
}

INSTANTIATE_TEST_SUITE_P(
    EveryCompressionFileAndPipe, NodeReader,
    ::testing::Values(Mode{log::Compression::kNone, false}, Mode{log::Compression::kNone, true},
                      Mode{log::Compression::kLz4, false}, Mode{log::Compression::kLz4, true},
                      Mode{log::Compression::kZstd, false}, Mode{log::Compression::kZstd, true}),
    [](const auto& info) {
      return compression_label(info.param.compression) + (info.param.via_pipe ? "_pipe" : "_file");
    });

// The checker must be able to fail: one flipped byte inside a chunk is a CRC error, not a pass.
TEST(NodeReaderCheck, ReportsAFlippedByteInAChunk) {
  ::auvkit::testing::TempDir dir;
  Expected expected;
  const auto file = write_file(dir / "bad.auv", log::Compression::kNone, false, expected);
  auto bytes = core::read_file(file.string());
  bytes[bytes.size() / 2] ^= std::byte{0x40};
  core::write_file_atomic(file.string(), bytes);
  std::string skip;
  const auto r = run_node_check(file, skip);
  if (!skip.empty()) GTEST_SKIP() << skip;
  ASSERT_FALSE(r.is_null());
  EXPECT_FALSE(r["valid"].get<bool>());
  ASSERT_FALSE(r["errors"].empty());
  EXPECT_NE(r["errors"][0].get<std::string>().find("CRC"), std::string::npos) << r["errors"].dump();
}

TEST(ProtoWriter, WritesThePipeAndTheFileByteForByteAlike) {
  ::auvkit::testing::TempDir dir;
  Expected a, b;
  write_file(dir / "file.auv", log::Compression::kZstd, false, a);
  write_file(dir / "pipe.auv", log::Compression::kZstd, true, b);
  EXPECT_EQ(core::read_file((dir / "file.auv").string()), core::read_file((dir / "pipe.auv").string()));
}

TEST(ProtoWriter, RegistersOneSchemaPerTypeAndOneChannelPerTopicAndType) {
  core::MemorySink sink;
  {
    log::McapWriter mcap(sink);
    ProtoWriter out(mcap);
    auvkit::Depth depth;
    depth.set_depth_m(3);
    out.write("/nav/depth", kStart, depth);
    out.write("/nav/depth", kStart + 1, depth);
    out.write("/nav/depth2", kStart + 2, depth);
    auvkit::Altitude alt;
    out.write("/nav/depth", kStart + 3, alt);  // a second type on a topic gets its own channel
    EXPECT_EQ(out.channel<auvkit::Depth>("/nav/depth"), out.channel<auvkit::Depth>("/nav/depth"));
    EXPECT_NE(out.channel<auvkit::Depth>("/nav/depth"), out.channel<auvkit::Altitude>("/nav/depth"));
    mcap.close();
  }
  core::MemorySource source(sink.bytes());
  log::StreamReader reader(source);
  log::MessageView view;
  std::vector<std::string> seen;
  while (reader.next_message(view)) {
    auvkit::Depth depth;
    auvkit::Altitude alt;
    if (parse(view, depth)) {
      EXPECT_EQ(depth.depth_m(), 3);
      EXPECT_FALSE(is_type<auvkit::Altitude>(view));
      seen.push_back(view.channel->topic + ":Depth");
    } else if (parse(view, alt)) {
      seen.push_back(view.channel->topic + ":Altitude");
    }
  }
  EXPECT_TRUE(reader.complete());
  EXPECT_EQ(seen, (std::vector<std::string>{"/nav/depth:Depth", "/nav/depth:Depth", "/nav/depth2:Depth",
                                            "/nav/depth:Altitude"}));
  EXPECT_EQ(reader.schemas().size(), 2u);
  EXPECT_EQ(reader.channels().size(), 3u);
  for (const auto& [id, s] : reader.schemas()) {
    EXPECT_EQ(s.encoding, "protobuf");
    EXPECT_TRUE(s.name == "auvkit.Depth" || s.name == "auvkit.Altitude") << s.name;
  }
}

TEST(Parse, NamesTopicAndTimeOfAMalformedMessage) {
  log::Schema schema{1, "auvkit.Depth", "protobuf", {}};
  log::Channel channel{1, 1, "/nav/depth", "protobuf", {}};
  const std::vector<std::byte> torn = {std::byte{0x21}, std::byte{0x01}};
  log::MessageView view;
  view.channel = &channel;
  view.schema = &schema;
  view.log_time = 77;
  view.data = torn;
  auvkit::Depth depth;
  try {
    parse(view, depth);
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nav/depth"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("log time 77"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace auvkit::msg
