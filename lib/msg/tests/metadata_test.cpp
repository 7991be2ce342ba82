#include "msg/metadata.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "core/io.h"
#include "log/stream_reader.h"
#include "log/writer.h"

namespace auvkit::msg {
namespace {

MissionMetadata sample_mission() {
  MissionMetadata m;
  m.origin_lat_deg = 63.4305149;  // Trondheim harbour
  m.origin_lon_deg = 10.3950528;
  m.origin_height_m = 0.1 + 0.2;  // not exactly 0.3: the text must keep every bit
  m.vehicle = "REMUS 100";
  m.mission = "dive 7";
  m.extra["operator"] = "ntnu";
  return m;
}

SensorMounting sample_mounting() {
  SensorMounting s;
  s.sensor = "oculus_m750d";
  s.frame_id = "oculus";
  s.x_m = 0.85;
  s.y_m = -0.02;
  s.z_m = 0.12;
  s.pitch_rad = 0.3490658503988659;  // 20 degrees down-tilt
  s.extra["serial"] = "12345";
  return s;
}

Provenance sample_provenance() {
  Provenance p;
  p.tool = "sonar-decode";
  p.version = "0.1.0";
  for (int i = 0; i < 12; ++i) p.arguments.push_back("arg" + std::to_string(i));  // > 10: numeric order
  p.inputs.push_back({"dive.xtf", std::string(64, 'a'), 123456789012});
  p.inputs.push_back({"-", std::string(64, 'b'), 0});
  p.options["decode.xtf.sound_speed_mps"] = "1500";
  p.summary["records.skipped"] = "3";
  return p;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

TEST(MissionMetadata, RoundTripsEveryBitAndKeepsExtraKeys) {
  const auto m = sample_mission();
  const auto entries = m.to_metadata();
  EXPECT_EQ(entries.at("format_version"), "1.0");
  EXPECT_EQ(entries.at("origin_lat_deg"), "63.4305149");
  EXPECT_EQ(entries.at("units"), "SI");
  EXPECT_EQ(entries.at("world_frame"), "NED at origin");
  EXPECT_EQ(MissionMetadata::from_metadata(entries), m);
}

TEST(MissionMetadata, RejectsMissingOriginBadNumbersAndNewerMajorVersions) {
  auto entries = sample_mission().to_metadata();
  auto without = entries;
  without.erase("origin_lat_deg");
  EXPECT_NE(error_of([&] { MissionMetadata::from_metadata(without); }).find("missing key origin_lat_deg"),
            std::string::npos);
  auto bad = entries;
  bad["origin_lon_deg"] = "10.4E";
  EXPECT_NE(error_of([&] { MissionMetadata::from_metadata(bad); }).find("origin_lon_deg = \"10.4E\""),
            std::string::npos);
  auto off = entries;
  off["origin_lat_deg"] = "91";
  EXPECT_NE(error_of([&] { MissionMetadata::from_metadata(off); }).find("not on the globe"),
            std::string::npos);
  auto newer = entries;
  newer["format_version"] = "2.0";
  EXPECT_NE(error_of([&] { MissionMetadata::from_metadata(newer); }).find("newer"), std::string::npos);
  auto minor = entries;
  minor["format_version"] = "1.7";  // additive changes only: still readable
  EXPECT_EQ(MissionMetadata::from_metadata(minor).format_version, "1.7");
}

TEST(SensorMounting, RoundTripsAndTakesTheSensorFromTheRecordName) {
  const auto s = sample_mounting();
  EXPECT_EQ(s.record_name(), "auvkit.mounting.oculus_m750d");
  EXPECT_EQ(SensorMounting::from_metadata(s.record_name(), s.to_metadata()), s);

  const auto bare = SensorMounting::from_metadata("auvkit.mounting.dvl", {{"z_m", "0.3"}});
  EXPECT_EQ(bare.sensor, "dvl");
  EXPECT_EQ(bare.frame_id, "dvl");
  EXPECT_EQ(bare.parent_frame_id, "body");
  EXPECT_EQ(bare.z_m, 0.3);
  EXPECT_NE(error_of([] {
              SensorMounting::from_metadata("auvkit.mounting.dvl", {{"yaw_rad", "nan"}});
            }).find("finite"),
            std::string::npos);
}

TEST(Provenance, RoundTripsArgumentsInNumericOrderInputsOptionsAndSummary) {
  const auto p = sample_provenance();
  const auto entries = p.to_metadata();
  EXPECT_EQ(entries.at("arg.11"), "arg11");
  EXPECT_EQ(entries.at("input.0.size_bytes"), "123456789012");
  EXPECT_EQ(entries.at("option.decode.xtf.sound_speed_mps"), "1500");
  EXPECT_EQ(Provenance::from_metadata(entries), p);
  EXPECT_NE(error_of([] { Provenance::from_metadata({{"arg.x", "a"}}); }).find("arg.x"), std::string::npos);
}

TEST(Provenance, NamesRecordsByIndex) {
  EXPECT_EQ(Provenance::record_name(3), "auvkit.provenance.3");
  EXPECT_EQ(provenance_index("auvkit.provenance.12"), 12u);
  EXPECT_EQ(provenance_index("auvkit.provenance."), std::nullopt);
  EXPECT_EQ(provenance_index("auvkit.provenance.1a"), std::nullopt);
  EXPECT_EQ(provenance_index("auvkit.mission"), std::nullopt);
}

TEST(GridChannelInfo, RoundTripsLayersWithDottedNames) {
  GridChannelInfo g;
  g.level = "emove";
  g.layers = {{"confidence", "1", "MAUV confidence", std::nullopt}, {"depth.m", "m", "", -9999.0}};
  const auto meta = g.to_channel_metadata();
  EXPECT_EQ(meta.at("auvkit.grid.layer.depth.m.nodata"), "-9999");
  EXPECT_EQ(GridChannelInfo::from_channel_metadata(meta), g);
}

// What a tool does: read its input's records, add its provenance, write them all to its output.
TEST(FileMetadata, CarriesRecordsThroughAnMcapFile) {
  FileMetadata in;
  in.add(std::string(kMissionRecord), sample_mission().to_metadata());
  in.add(sample_mounting().record_name(), sample_mounting().to_metadata());
  auto moved = sample_mounting();
  moved.x_m = 0.9;
  in.add(moved.record_name(), moved.to_metadata());  // replaces the first
  in.add(Provenance::record_name(7), sample_provenance().to_metadata());
  in.add("vendor.notes", {{"k", "v"}});
  ASSERT_EQ(in.mountings.size(), 1u);
  EXPECT_EQ(in.mounting("oculus_m750d")->x_m, 0.9);
  EXPECT_EQ(in.mounting("nope"), nullptr);
  auto second = sample_provenance();
  second.tool = "detect";
  in.provenance.push_back(second);

  core::MemorySink sink;
  {
    log::McapWriter writer(sink);
    in.write(writer);
    writer.close();
  }
  core::MemorySource source(sink.bytes());
  log::StreamReader reader(source);
  while (reader.next_record()) {
  }
  ASSERT_TRUE(reader.complete());
  FileMetadata out;
  std::vector<std::string> names;
  for (const auto& m : reader.metadata()) {
    names.push_back(m.name);
    out.add(m.name, m.metadata);
  }
  EXPECT_EQ(names, (std::vector<std::string>{"auvkit.mission", "auvkit.mounting.oculus_m750d",
                                             "auvkit.provenance.0", "auvkit.provenance.1", "vendor.notes"}));
  EXPECT_EQ(out.mission, in.mission);
  EXPECT_EQ(out.mountings, in.mountings);
  EXPECT_EQ(out.provenance, in.provenance);
  EXPECT_EQ(out.other, in.other);
}

}  // namespace
}  // namespace auvkit::msg
