#include "log/tests/test_util.h"

#include <algorithm>
#include <cmath>
#include <random>

#include "core/error.h"
#include "log/wire.h"

namespace auvkit::log::testing {

std::vector<std::byte> to_bytes(std::string_view text) {
  std::vector<std::byte> out(text.size());
  std::memcpy(out.data(), text.data(), text.size());
  return out;
}

void PrintTo(const CapturedMessage& m, std::ostream* os) {
  *os << "{" << m.topic << " seq=" << m.sequence << " log=" << m.log_time << " pub=" << m.publish_time
      << " bytes=" << m.data.size() << " @" << m.offset << "}";
}

CapturedMessage capture(const MessageView& view) {
  return {view.channel->topic,
          view.sequence,
          view.log_time,
          view.publish_time,
          std::vector<std::byte>(view.data.begin(), view.data.end()),
          view.offset};
}

StreamResult read_stream(std::span<const std::byte> file, bool seekable, ReaderOptions options) {
  StreamResult result;
  core::MemorySource source(file, "<test>", seekable);
  std::unique_ptr<StreamReader> reader;
  try {
    reader = std::make_unique<StreamReader>(source, options);
  } catch (const core::InputError&) {
    result.threw = true;
    return result;
  }
  MessageView view;
  while (reader->next_message(view)) result.messages.push_back(capture(view));
  result.damage = reader->damage();
  result.complete = reader->complete();
  return result;
}

std::vector<CapturedMessage> read_indexed(std::span<const std::byte> file, const ReadFilter& filter) {
  core::MemorySource source(file, "<test>", true);
  auto reader = IndexedReader::open(source);
  std::vector<CapturedMessage> out;
  if (!reader->has_index()) return out;
  reader->read_messages(filter, [&](const MessageView& m) {
    out.push_back(capture(m));
    return true;
  });
  return out;
}

Mission write_mission(const MissionSpec& spec, const WriterOptions& options) {
  Mission mission;
  core::MemorySink sink;
  std::mt19937 rng(spec.seed);
  {
    McapWriter writer(sink, options);
    auto ping_schema = writer.add_schema("auvkit.SidescanPing", "protobuf", to_bytes("ping descriptor set"));
    auto nav_schema = writer.add_schema("foxglove.PoseInFrame", "protobuf", to_bytes("pose descriptor set"));
    uint16_t port = writer.add_channel(ping_schema, "/sonar/sss/port", "protobuf", {{"side", "port"}});
    uint16_t starboard =
        writer.add_channel(ping_schema, "/sonar/sss/starboard", "protobuf", {{"side", "stbd"}});
    uint16_t pose = writer.add_channel(nav_schema, "/nav/pose", "protobuf");
    uint16_t depth = writer.add_channel(0, "/nav/depth", "json");  // schemaless
    const uint16_t ping_channels[2] = {port, starboard};
    const std::string ping_topics[2] = {"/sonar/sss/port", "/sonar/sss/starboard"};

    auto emit = [&](uint16_t channel, const std::string& topic, uint64_t t, std::vector<std::byte> data) {
      writer.write_message(channel, t, t - 1000, data);
      mission.messages.push_back({topic, 0, t, t - 1000, std::move(data), 0});
    };
    const uint64_t t0 = 1'700'000'000'000'000'000ull;
    const uint64_t ping_period = 100'000'000;  // 10 Hz
    std::uniform_int_distribution<int> noise(-40, 40);
    std::uniform_int_distribution<int> jitter(0, 2'000'000);
    for (int i = 0; i < spec.pings; ++i) {
      uint64_t t = t0 + i * ping_period;
      for (int side = 0; side < 2; ++side) {
        // Backscatter-like: a decaying envelope plus noise, so it compresses like real sonar.
        std::vector<std::byte> samples(static_cast<size_t>(spec.samples_per_ping) * 2);
        for (int s = 0; s < spec.samples_per_ping; ++s) {
          int v = static_cast<int>(20000 * std::exp(-s / 80.0)) + 500 + noise(rng);
          uint16_t u = static_cast<uint16_t>(std::clamp(v, 0, 65535));
          std::memcpy(samples.data() + 2 * static_cast<size_t>(s), &u, 2);
        }
        emit(ping_channels[side], ping_topics[side], t + 10 * static_cast<uint64_t>(side) + static_cast<uint64_t>(jitter(rng)), std::move(samples));
      }
      for (int k = 0; k < spec.nav_per_ping; ++k) {
        uint64_t tn = t + k * (ping_period / spec.nav_per_ping);
        std::string pose_text = "pose " + std::to_string(i) + "." + std::to_string(k);
        emit(pose, "/nav/pose", tn, to_bytes(pose_text));
      }
      emit(depth, "/nav/depth", t + 5, to_bytes("{\"depth_m\":" + std::to_string(10 + i % 7) + "}"));
      if (spec.attachment && i == spec.pings / 2) {
        writer.write_attachment("calibration.yaml", "text/yaml", t, t - 5, to_bytes("gain: 3\n"));
        writer.write_metadata("mission", {{"vehicle", "test-auv"}, {"origin_lat", "43.1"}});
      }
    }
    writer.close();
    mission.statistics = writer.statistics();
  }
  // Sequence numbers: the writer counts per channel from 0.
  std::map<std::string, uint32_t> next;
  for (auto& m : mission.messages) m.sequence = next[m.topic]++;
  mission.file = sink.take();
  return mission;
}

std::vector<TopRecord> walk_top_level(std::span<const std::byte> file) {
  std::vector<TopRecord> out;
  uint64_t pos = 8;
  while (pos + 9 <= file.size()) {
    uint8_t opcode = static_cast<uint8_t>(file[pos]);
    uint64_t length = 0;
    std::memcpy(&length, file.data() + pos + 1, 8);
    if (length > file.size() - pos - 9) break;
    out.push_back({opcode, pos, 9 + length});
    pos += 9 + length;
    if (opcode == static_cast<uint8_t>(Opcode::kFooter)) break;
  }
  return out;
}

namespace {
nlohmann::json num(uint64_t v) { return std::to_string(v); }
nlohmann::json bytes(std::span<const std::byte> b) {
  nlohmann::json a = nlohmann::json::array();
  for (std::byte x : b) a.push_back(std::to_string(static_cast<unsigned>(x)));
  return a;
}
nlohmann::json string_map(const std::map<std::string, std::string>& m) {
  nlohmann::json o = nlohmann::json::object();
  for (const auto& [k, v] : m) o[k] = v;
  return o;
}
nlohmann::json id_map(const std::map<uint16_t, uint64_t>& m) {
  nlohmann::json o = nlohmann::json::object();
  for (const auto& [k, v] : m) o[std::to_string(k)] = std::to_string(v);
  return o;
}
}  // namespace

nlohmann::json dump_record(const Record& record) {
  std::vector<std::pair<std::string, nlohmann::json>> f;
  std::visit(
      [&](const auto& r) {
        using T = std::decay_t<decltype(r)>;
        if constexpr (std::is_same_v<T, Header>) {
          f = {{"profile", r.profile}, {"library", r.library}};
        } else if constexpr (std::is_same_v<T, Footer>) {
          f = {{"summary_start", num(r.summary_start)},
               {"summary_offset_start", num(r.summary_offset_start)},
               {"summary_crc", num(r.summary_crc)}};
        } else if constexpr (std::is_same_v<T, Schema>) {
          f = {{"id", num(r.id)}, {"name", r.name}, {"encoding", r.encoding}, {"data", bytes(r.data)}};
        } else if constexpr (std::is_same_v<T, Channel>) {
          f = {{"id", num(r.id)},
               {"schema_id", num(r.schema_id)},
               {"topic", r.topic},
               {"message_encoding", r.message_encoding},
               {"metadata", string_map(r.metadata)}};
        } else if constexpr (std::is_same_v<T, Message>) {
          f = {{"channel_id", num(r.channel_id)},
               {"sequence", num(r.sequence)},
               {"log_time", num(r.log_time)},
               {"publish_time", num(r.publish_time)},
               {"data", bytes(r.data)}};
        } else if constexpr (std::is_same_v<T, Chunk>) {
          f = {{"message_start_time", num(r.message_start_time)},
               {"message_end_time", num(r.message_end_time)},
               {"uncompressed_size", num(r.uncompressed_size)},
               {"uncompressed_crc", num(r.uncompressed_crc)},
               {"compression", r.compression}};
        } else if constexpr (std::is_same_v<T, MessageIndex>) {
          nlohmann::json entries = nlohmann::json::array();
          for (const auto& [t, o] : r.records) entries.push_back({num(t), num(o)});
          f = {{"channel_id", num(r.channel_id)}, {"records", entries}};
        } else if constexpr (std::is_same_v<T, ChunkIndex>) {
          f = {{"message_start_time", num(r.message_start_time)},
               {"message_end_time", num(r.message_end_time)},
               {"chunk_start_offset", num(r.chunk_start_offset)},
               {"chunk_length", num(r.chunk_length)},
               {"message_index_offsets", id_map(r.message_index_offsets)},
               {"message_index_length", num(r.message_index_length)},
               {"compression", r.compression},
               {"compressed_size", num(r.compressed_size)},
               {"uncompressed_size", num(r.uncompressed_size)}};
        } else if constexpr (std::is_same_v<T, Attachment>) {
          // The conformance lists leave the CRC out.
          f = {{"log_time", num(r.log_time)},
               {"create_time", num(r.create_time)},
               {"name", r.name},
               {"media_type", r.media_type},
               {"data", bytes(r.data)}};
        } else if constexpr (std::is_same_v<T, AttachmentIndex>) {
          f = {{"offset", num(r.offset)},       {"length", num(r.length)},
               {"log_time", num(r.log_time)},   {"create_time", num(r.create_time)},
               {"data_size", num(r.data_size)}, {"name", r.name},
               {"media_type", r.media_type}};
        } else if constexpr (std::is_same_v<T, Statistics>) {
          f = {{"message_count", num(r.message_count)},
               {"schema_count", num(r.schema_count)},
               {"channel_count", num(r.channel_count)},
               {"attachment_count", num(r.attachment_count)},
               {"metadata_count", num(r.metadata_count)},
               {"chunk_count", num(r.chunk_count)},
               {"message_start_time", num(r.message_start_time)},
               {"message_end_time", num(r.message_end_time)},
               {"channel_message_counts", id_map(r.channel_message_counts)}};
        } else if constexpr (std::is_same_v<T, Metadata>) {
          f = {{"name", r.name}, {"metadata", string_map(r.metadata)}};
        } else if constexpr (std::is_same_v<T, MetadataIndex>) {
          f = {{"offset", num(r.offset)}, {"length", num(r.length)}, {"name", r.name}};
        } else if constexpr (std::is_same_v<T, SummaryOffset>) {
          f = {{"group_opcode", num(r.group_opcode)},
               {"group_start", num(r.group_start)},
               {"group_length", num(r.group_length)}};
        } else if constexpr (std::is_same_v<T, DataEnd>) {
          f = {{"data_section_crc", num(r.data_section_crc)}};
        } else if constexpr (std::is_same_v<T, UnknownRecord>) {
          f = {{"opcode", num(r.opcode)}, {"data", bytes(r.data)}};
        }
      },
      record);
  std::sort(f.begin(), f.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  nlohmann::json fields = nlohmann::json::array();
  for (auto& [name, value] : f) fields.push_back(nlohmann::json::array({name, std::move(value)}));
  return {{"type", std::string(record_type_name(record))}, {"fields", std::move(fields)}};
}

}  // namespace auvkit::log::testing
