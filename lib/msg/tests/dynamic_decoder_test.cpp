#include "msg/dynamic_decoder.h"

#include <google/protobuf/util/json_util.h>
#include <google/protobuf/util/message_differencer.h>
#include <gtest/gtest.h>

#include <map>
#include <memory>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "core/error.h"
#include "fill.h"
#include "foxglove/PoseInFrame.pb.h"
#include "msg/catalog.h"
#include "msg/descriptor_set.h"
#include "msg/samples.h"
#include "msg/stamp.h"

namespace auvkit::msg {
namespace {
namespace gp = google::protobuf;

log::Schema schema_of(const gp::Descriptor* type, uint16_t id = 1) {
  return log::Schema{id, type->full_name(), "protobuf", file_descriptor_set(type)};
}

std::vector<std::byte> bytes_of(const gp::Message& m) {
  std::string s = m.SerializeAsString();
  auto b = std::as_bytes(std::span(s.data(), s.size()));
  return {b.begin(), b.end()};
}

std::map<std::string, FlatField> by_path(const std::vector<FlatField>& fields) {
  std::map<std::string, FlatField> m;
  for (const auto& f : fields) EXPECT_TRUE(m.emplace(f.path, f).second) << "path twice: " << f.path;
  return m;
}

TEST(DynamicDecoder, JsonRoundTripsEverySchemaThroughTheGeneratedType) {
  DynamicDecoder decoder;
  uint16_t id = 1;
  for (const auto* type : all_schemas()) {
    SCOPED_TRACE(type->full_name());
    std::unique_ptr<gp::Message> original(gp::MessageFactory::generated_factory()->GetPrototype(type)->New());
    testing::fill_all_fields(*original, id);
    const auto schema = schema_of(type, id++);
    const auto data = bytes_of(*original);

    EXPECT_EQ(decoder.type(schema)->DebugString(), type->DebugString());
    EXPECT_EQ(bytes_of(*decoder.decode(schema, data)), data);

    const std::string json = decoder.to_json(schema, data);
    std::unique_ptr<gp::Message> back(original->New());
    ASSERT_TRUE(gp::util::JsonStringToMessage(json, back.get()).ok()) << json;
    EXPECT_TRUE(gp::util::MessageDifferencer::Equals(*back, *original)) << json;
  }
}

TEST(DynamicDecoder, JsonUsesProtoFieldNamesAndPrintsDefaults) {
  auvkit::Depth depth;
  depth.set_stamp_ns(1'700'000'000'123'456'789);
  depth.set_depth_m(12.5);
  DynamicDecoder decoder;
  const std::string json = decoder.to_json(schema_of(depth.GetDescriptor()), bytes_of(depth));
  EXPECT_NE(json.find("\"stamp_ns\":\"1700000000123456789\""), std::string::npos) << json;
  EXPECT_NE(json.find("\"depth_m\":12.5"), std::string::npos) << json;
  EXPECT_NE(json.find("\"depth_stddev_m\":0"), std::string::npos) << json;
  // proto3 `optional` fields that are absent stay absent.
  EXPECT_EQ(json.find("pressure_pa"), std::string::npos) << json;
  const std::string lean =
      decoder.to_json(schema_of(depth.GetDescriptor()), bytes_of(depth), {.include_defaults = false});
  EXPECT_EQ(lean.find("depth_stddev_m"), std::string::npos) << lean;
}

TEST(DynamicDecoder, FlattensPathsEnumsOptionalsAndBeams) {
  auvkit::DvlVelocity dvl;
  dvl.set_stamp_ns(42);
  dvl.set_lock(auvkit::DvlVelocity::LOCK_BOTTOM);
  dvl.mutable_velocity_mps()->set_x(1.25);
  for (int i = 0; i < 4; ++i) {
    auto* b = dvl.add_beams();
    b->set_id(i);
    b->set_range_m(10.0 + i);
    b->set_valid(i != 2);
  }
  DynamicDecoder decoder;
  std::vector<FlatField> out;
  decoder.flatten(schema_of(dvl.GetDescriptor()), bytes_of(dvl), out);
  const auto f = by_path(out);
  EXPECT_EQ(f.at("stamp_ns").value, "42");
  EXPECT_EQ(f.at("lock").value, "LOCK_BOTTOM");
  EXPECT_TRUE(f.at("lock").is_text);
  EXPECT_EQ(f.at("velocity_mps.x").value, "1.25");
  EXPECT_EQ(f.at("velocity_mps.z").value, "0");
  EXPECT_EQ(f.at("beams[3].range_m").value, "13");
  EXPECT_EQ(f.at("beams[2].valid").value, "false");
  // An unset sub-message: its columns are there, empty.
  EXPECT_EQ(f.at("beams[0].direction.x").value, "");
  // Absent optional scalar: present as a column, empty.
  EXPECT_EQ(f.at("altitude_m").value, "");
  EXPECT_EQ(f.count("beams[4].id"), 0u);

  dvl.set_altitude_m(3.5);
  std::vector<FlatField> again;
  decoder.flatten(schema_of(dvl.GetDescriptor()), bytes_of(dvl), again);
  ASSERT_EQ(again.size(), out.size());
  for (size_t i = 0; i < out.size(); ++i) EXPECT_EQ(again[i].path, out[i].path);
  EXPECT_EQ(by_path(again).at("altitude_m").value, "3.5");
}

TEST(DynamicDecoder, FlattenSummarizesLongArraysAndLargeBytes) {
  auvkit::MultibeamPing ping;
  ping.set_beam_count(256);
  for (int i = 0; i < 256; ++i) ping.add_beam_angle_rad(-1.0f + i / 128.0f);
  const std::vector<uint8_t> small = {1, 2, 3};
  set_samples<uint8_t>(*ping.mutable_seabed_image(), small);
  std::vector<FlatField> out;
  flatten_message(ping, out);
  auto f = by_path(out);
  EXPECT_EQ(f.at("beam_angle_rad").value, "<256 items>");
  EXPECT_EQ(f.at("seabed_image.data").value, "AQID");  // base64 of 01 02 03
  EXPECT_EQ(f.at("seabed_image.format").value, "SAMPLE_FORMAT_UINT8");
  EXPECT_EQ(f.at("seabed_image.scale").value, "");

  const std::vector<uint16_t> large(4096, 7);
  set_samples<uint16_t>(*ping.mutable_seabed_image(), large);
  flatten_message(ping, out, {.max_repeated = 1000, .max_bytes = 16});
  f = by_path(out);
  EXPECT_EQ(f.at("seabed_image.data").value, "<8192 bytes>");
  EXPECT_EQ(f.at("beam_angle_rad[255]").value, "0.9921875");
}

TEST(DynamicDecoder, FlattensTimestampsAsNanoseconds) {
  foxglove::PoseInFrame pose;
  set_timestamp(*pose.mutable_timestamp(), 1'700'000'000'000'000'123);
  pose.set_frame_id("world");
  pose.mutable_pose()->mutable_orientation()->set_w(1.0);
  std::vector<FlatField> out;
  flatten_message(pose, out);
  const auto f = by_path(out);
  EXPECT_EQ(f.at("timestamp").value, "1700000000000000123");
  EXPECT_EQ(f.at("frame_id").value, "world");
  EXPECT_EQ(f.at("pose.orientation.w").value, "1");
  EXPECT_EQ(f.count("timestamp.seconds"), 0u);
}

TEST(DynamicDecoder, RejectsBadSchemasAndMessagesNamingTheSchema) {
  DynamicDecoder decoder;
  auto depth = schema_of(auvkit::Depth::descriptor(), 3);
  auto expect_error = [&](const log::Schema& s, std::span<const std::byte> data, const std::string& needle) {
    try {
      decoder.to_json(s, data);
      ADD_FAILURE() << "no error for " << needle;
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  auvkit::Depth msg;
  msg.set_depth_m(1);
  const auto data = bytes_of(msg);

  auto ros = depth;
  ros.encoding = "ros1msg";
  expect_error(ros, data, "ros1msg");
  auto garbage = depth;
  garbage.data.assign(10, std::byte{0xff});
  expect_error(garbage, data, "not a FileDescriptorSet");
  auto renamed = depth;
  renamed.name = "auvkit.Nope";
  expect_error(renamed, data, "auvkit.Nope");
  const std::vector<std::byte> torn = {std::byte{0x21}, std::byte{0x00}};  // field 4 double, cut short
  expect_error(depth, torn, "does not parse");
}

TEST(DynamicDecoder, ReloadsWhenASchemaIdIsReusedForAnotherType) {
  DynamicDecoder decoder;
  EXPECT_EQ(decoder.type(schema_of(auvkit::Depth::descriptor(), 5))->full_name(), "auvkit.Depth");
  EXPECT_EQ(decoder.type(schema_of(auvkit::Altitude::descriptor(), 5))->full_name(), "auvkit.Altitude");
}

TEST(DynamicDecoder, ReadsASetThatLeavesOutWellKnownTypes) {
  auto set = file_descriptor_set_proto(foxglove::PoseInFrame::descriptor());
  gp::FileDescriptorSet lean;
  for (const auto& f : set.file()) {
    if (f.name() != "google/protobuf/timestamp.proto") *lean.add_file() = f;
  }
  std::string bytes = lean.SerializeAsString();
  auto b = std::as_bytes(std::span(bytes.data(), bytes.size()));
  log::Schema schema{1, "foxglove.PoseInFrame", "protobuf", {b.begin(), b.end()}};
  foxglove::PoseInFrame pose;
  set_timestamp(*pose.mutable_timestamp(), 2'000'000'000);
  DynamicDecoder decoder;
  EXPECT_NE(decoder.to_json(schema, bytes_of(pose)).find("1970-01-01T00:00:02Z"), std::string::npos);
}

}  // namespace
}  // namespace auvkit::msg
