#include "tools/log_io.h"

#include <algorithm>
#include <regex>

#include "core/error.h"

namespace auvkit::tools {

void add_writer_options(core::OptionTable& table) {
  table.add({.key = "compression", .flag = "compression", .type = core::OptionType::kChoice,
         .default_value = "zstd", .help = "chunk compression of the output",
         .choices = {"zstd", "lz4", "none"}});
  table.add({.key = "chunk_size", .flag = "chunk-size", .type = core::OptionType::kInt,
         .default_value = std::to_string(4 << 20), .help = "uncompressed size at which a chunk is closed",
         .unit = "bytes", .min = 1024, .max = double(1 << 30)});
  table.add({.key = "zstd_level", .flag = "zstd-level", .type = core::OptionType::kInt, .default_value = "3",
         .help = "zstd compression level", .min = 1, .max = 19});
}

log::WriterOptions writer_options(const core::OptionValues& values) {
  log::WriterOptions o;
  o.compression = log::parse_compression(values.get_string("compression"));
  o.chunk_size = static_cast<uint64_t>(values.get_int("chunk_size"));
  o.zstd_level = static_cast<int>(values.get_int("zstd_level"));
  o.library = core::version_string();
  return o;
}

LogInput::LogInput(const std::string& path)
    : path_(path), source_(std::make_unique<core::DigestingSource>(core::open_source(path))) {}

msg::InputDigest LogInput::digest() {
  msg::InputDigest d;
  d.name = path_;
  d.size_bytes = source_->position();
  d.sha256 = source_->hex_digest();
  return d;
}

LogOutput::LogOutput(const core::Invocation& inv, const log::WriterOptions& options)
    : LogOutput(inv, inv.output, options) {}

LogOutput::LogOutput(const core::Invocation& inv, const std::string& path, const log::WriterOptions& options)
    : inv_(inv), sink_(core::open_sink(path)), writer_(std::make_unique<log::McapWriter>(*sink_, options)) {}

LogOutput::~LogOutput() = default;  // an unfinished output's temporary file is removed by its sink

void LogOutput::write(const log::MessageView& m) {
  auto it = channel_map_.find(m.channel);
  if (it == channel_map_.end()) {
    uint16_t schema_id = 0;
    if (m.schema) schema_id = writer_->add_schema(m.schema->name, m.schema->encoding, m.schema->data);
    uint16_t id = writer_->add_channel(schema_id, m.channel->topic, m.channel->message_encoding, m.channel->metadata);
    it = channel_map_.emplace(m.channel, id).first;
  }
  writer_->write_message(it->second, m.log_time, m.publish_time, m.data, m.sequence);
  ++messages_;
}

void LogOutput::pass_metadata(const log::Metadata& record) {
  if (msg::provenance_index(record.name)) {
    // Earlier tools' provenance keeps its order; several inputs' histories are numbered one after another.
    auto entries = record.metadata;
    std::pair<std::string, std::map<std::string, std::string>> key{"provenance", entries};
    if (std::find(passed_.begin(), passed_.end(), key) != passed_.end()) return;
    passed_.push_back(key);
    writer_->write_metadata(msg::Provenance::record_name(provenance_count_++), entries);
    return;
  }
  std::pair<std::string, std::map<std::string, std::string>> key{record.name, record.metadata};
  if (std::find(passed_.begin(), passed_.end(), key) != passed_.end()) return;
  passed_.push_back(key);
  writer_->write_metadata(record.name, record.metadata);
}

void LogOutput::pass_attachment(std::string_view name, std::string_view media_type, uint64_t log_time,
                                uint64_t create_time, std::span<const std::byte> data) {
  writer_->write_attachment(name, media_type, log_time, create_time, data);
}

void LogOutput::finish(const core::RunSummary& summary) {
  msg::Provenance p;
  p.tool = inv_.tool;
  p.version = core::version_string();
  p.arguments = inv_.arguments;
  p.inputs = inputs_;
  p.options = inv_.options.effective();
  auto j = summary.to_json();
  for (auto it = j.begin(); it != j.end(); ++it) {
    if (it->is_structured() || it.key() == "tool") continue;
    p.summary[it.key()] = it->is_string() ? it->get<std::string>() : it->dump();
  }
  writer_->write_metadata(msg::Provenance::record_name(provenance_count_++), p.to_metadata());
  writer_->close();
  sink_->commit();
}

struct TopicFilter::Compiled {
  std::string text;
  std::regex re;
};

TopicFilter::TopicFilter(const std::vector<std::string>& patterns) {
  for (const auto& p : patterns) {
    try {
      patterns_.push_back(std::make_shared<Compiled>(Compiled{p, std::regex(p, std::regex::ECMAScript)}));
    } catch (const std::regex_error& e) {
      throw core::UsageError("--topic '" + p + "' is not a valid regular expression: " + e.what());
    }
  }
}

bool TopicFilter::matches(const std::string& topic) const {
  if (patterns_.empty()) return true;
  auto it = cache_.find(topic);
  if (it != cache_.end()) return it->second;
  bool hit = false;
  for (const auto& p : patterns_) hit = hit || std::regex_search(topic, p->re);
  cache_.emplace(topic, hit);
  return hit;
}

}  // namespace auvkit::tools
