#include "bench_data.h"

#include <algorithm>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>

#include "log/stream_reader.h"
#include "testing/sample_log.h"

namespace auvkit::bench {

Mission capture_mission(double unique_s) {
  testing::SampleLogOptions options;
  options.duration_s = unique_s;
  options.writer.compression = log::Compression::kNone;
  core::MemorySink sink;
  const testing::SampleLogCounts counts = testing::write_sample_log(sink, options);

  Mission mission;
  mission.start_ns = options.start_ns;
  mission.period_ns = static_cast<uint64_t>(unique_s * 1e9);
  core::MemorySource source(sink.bytes());
  log::StreamReader reader(source);
  std::map<uint16_t, uint16_t> channel_index;  // file channel id -> index in mission.channels
  log::MessageView view;
  while (reader.next_message(view)) {
    auto [it, inserted] = channel_index.try_emplace(view.channel->id, 0);
    if (inserted) {
      Mission::ChannelDef def;
      if (view.schema) {
        uint16_t s = 0;
        while (s < mission.schemas.size() && mission.schemas[s].id != view.schema->id) ++s;
        if (s == mission.schemas.size()) mission.schemas.push_back(*view.schema);
        def.schema_index = static_cast<uint16_t>(s + 1);
      }
      def.topic = view.channel->topic;
      def.message_encoding = view.channel->message_encoding;
      def.metadata = view.channel->metadata;
      it->second = static_cast<uint16_t>(mission.channels.size());
      mission.channels.push_back(std::move(def));
    }
    mission.messages.push_back({it->second, view.log_time, view.publish_time,
                                std::vector<std::byte>(view.data.begin(), view.data.end())});
    mission.payload_bytes += view.data.size();
  }
  if (reader.damage() || !reader.complete() || mission.messages.size() != counts.messages()) {
    throw std::runtime_error("bench: the sample mission did not read back whole (" +
                             std::to_string(mission.messages.size()) + " of " +
                             std::to_string(counts.messages()) + " messages)");
  }
  mission.metadata = reader.metadata();
  return mission;
}

ReplayResult replay_mission(const Mission& mission, core::ByteSink& sink, const log::WriterOptions& options,
                            const ReplayLimit& limit) {
  log::McapWriter writer(sink, options);
  std::vector<uint16_t> schema_ids;
  for (const auto& s : mission.schemas) schema_ids.push_back(writer.add_schema(s.name, s.encoding, s.data));
  std::vector<uint16_t> channel_ids;
  for (const auto& c : mission.channels) {
    uint16_t schema = c.schema_index == 0 ? 0 : schema_ids[c.schema_index - 1u];
    channel_ids.push_back(writer.add_channel(schema, c.topic, c.message_encoding, c.metadata));
  }
  for (const auto& m : mission.metadata) writer.write_metadata(m.name, m.metadata);

  const uint64_t mission_limit_ns =
      limit.mission_s ? static_cast<uint64_t>(*limit.mission_s * 1e9) : std::numeric_limits<uint64_t>::max();
  ReplayResult result;
  result.start_ns = mission.start_ns;
  bool done = false;
  for (uint64_t cycle = 0; !done; ++cycle) {
    const uint64_t shift_ns = cycle * mission.period_ns;
    for (const auto& m : mission.messages) {
      const uint64_t t = m.log_time_ns + shift_ns;
      if (result.messages > 0 && (t - mission.start_ns >= mission_limit_ns ||
                                  (limit.file_bytes && writer.bytes_written() >= *limit.file_bytes))) {
        done = true;
        break;
      }
      writer.write_message(channel_ids[m.channel_index], t, m.publish_time_ns + shift_ns, m.data);
      ++result.messages;
      result.payload_bytes += m.data.size();
      result.end_ns = t;
    }
    if (!limit.mission_s && !limit.file_bytes) break;  // no limit: one cycle
  }
  writer.close();
  result.file_bytes = writer.bytes_written();
  result.mission_s = static_cast<double>(result.end_ns - result.start_ns) * 1e-9;
  return result;
}

std::string compression_label(log::Compression compression) {
  switch (compression) {
    case log::Compression::kNone:
      return "none";
    case log::Compression::kLz4:
      return "lz4";
    case log::Compression::kZstd:
      return "zstd";
  }
  return "?";
}

uint64_t touch(std::span<const std::byte> bytes) {
  const std::byte* p = bytes.data();
  const size_t n = bytes.size();
  // Four independent accumulators keep the loop load-bound rather than XOR-latency-bound.
  uint64_t a = 0, b = 0, c = 0, d = 0;
  size_t i = 0;
  for (; i + 32 <= n; i += 32) {
    uint64_t w[4];
    std::memcpy(w, p + i, sizeof w);
    a ^= w[0];
    b ^= w[1];
    c ^= w[2];
    d ^= w[3];
  }
  for (; i < n; ++i) a ^= static_cast<uint64_t>(p[i]) << (8 * (i % 8));
  return a ^ b ^ c ^ d;
}

std::string Flags::get(const std::string& name, const std::string& fallback) const {
  auto it = values.find(name);
  return it == values.end() ? fallback : it->second;
}

double Flags::get_double(const std::string& name, double fallback) const {
  auto it = values.find(name);
  if (it == values.end()) return fallback;
  size_t used = 0;
  double v = std::stod(it->second, &used);
  if (used != it->second.size())
    throw std::invalid_argument("--" + name + " = '" + it->second + "', not a number");
  return v;
}

Flags parse_flags(int argc, char** argv, const std::vector<std::string>& known) {
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    if (arg.rfind("--", 0) != 0 || arg == "--") {
      flags.positional.push_back(arg);
      continue;
    }
    std::string name = arg.substr(2), value;
    if (auto eq = name.find('='); eq != std::string::npos) {
      value = name.substr(eq + 1);
      name.resize(eq);
    } else {
      if (i + 1 >= argc) throw std::invalid_argument("--" + name + " needs a value");
      value = argv[++i];
    }
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      throw std::invalid_argument("unknown option --" + name);
    }
    flags.values[name] = value;
  }
  return flags;
}

std::string json_string(const std::string& text) {
  std::string out = "\"";
  for (char ch : text) {
    if (ch == '"' || ch == '\\') {
      out += '\\';
      out += ch;
    } else if (static_cast<unsigned char>(ch) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\u%04x", ch);
      out += buf;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}

uint64_t peak_rss_kb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stoull(line.substr(6));
  }
  return 0;
}

}  // namespace auvkit::bench
