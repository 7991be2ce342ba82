#include "tools/log_reader.h"

#include "core/error.h"
#include "core/time.h"

namespace auvkit::tools {

FilteredReader::FilteredReader(LogInput& input, const MessageFilter& filter, bool use_index, Callbacks callbacks)
    : input_(input), filter_(filter), topics_(filter.topics), callbacks_(std::move(callbacks)) {
  if (use_index && input.seekable()) {
    auto reader = log::IndexedReader::open(input.source());
    if (reader->has_index()) {
      indexed_ = std::move(reader);
      if (callbacks_.metadata) {
        for (const auto& mi : indexed_->metadata_indexes()) callbacks_.metadata(indexed_->read_metadata(mi));
      }
      if (callbacks_.attachment) {
        for (const auto& ai : indexed_->attachment_indexes()) {
          auto a = indexed_->read_attachment(ai);
          callbacks_.attachment(a.name, a.media_type, a.log_time, a.create_time, a.data);
        }
      }
      const auto& stats = indexed_->statistics();
      resolve_window(stats ? stats->message_start_time : 0);
      log::ReadFilter rf;
      rf.start_ns = start_ns_;
      rf.end_ns = end_ns_;
      // The index filters by exact topic names: expand the patterns over the file's channels.
      if (!topics_.empty()) {
        for (const auto& [id, ch] : indexed_->channels()) {
          if (topics_.matches(ch.topic)) rf.topics.push_back(ch.topic);
        }
        // An empty topic list would mean "every topic" to the index.
        if (rf.topics.empty()) return;
      }
      cursor_ = indexed_->messages(rf);
      return;
    }
  }
  stream_ = std::make_unique<log::StreamReader>(input.source());
}

FilteredReader::~FilteredReader() = default;

void FilteredReader::resolve_window(uint64_t first_time) {
  window_resolved_ = true;
  if (!filter_.start.empty()) start_ns_ = core::parse_time_ns(filter_.start, first_time);
  if (!filter_.end.empty()) end_ns_ = core::parse_time_ns(filter_.end, first_time);
  if (end_ns_ < start_ns_) {
    throw core::UsageError("--end (" + core::format_time_ns(end_ns_) + ") is before --start (" +
                           core::format_time_ns(start_ns_) + ")");
  }
}

bool FilteredReader::next(log::MessageView& m) {
  if (indexed_) return cursor_ && cursor_->next(m);
  for (;;) {
    auto rec = stream_->next_record();
    if (!rec) return false;
    if (auto* msg = std::get_if<log::Message>(&*rec)) {
      auto ch = stream_->channels().find(msg->channel_id);
      if (ch == stream_->channels().end()) continue;  // the reader reports it as damage
      if (!window_resolved_) resolve_window(msg->log_time);
      if (msg->log_time < start_ns_ || msg->log_time >= end_ns_) continue;
      if (!topics_.matches(ch->second.topic)) continue;
      m.channel = &ch->second;
      auto sc = stream_->schemas().find(ch->second.schema_id);
      m.schema = sc == stream_->schemas().end() ? nullptr : &sc->second;
      m.sequence = msg->sequence;
      m.log_time = msg->log_time;
      m.publish_time = msg->publish_time;
      m.data = msg->data;
      m.offset = stream_->record_offset();
      return true;
    }
    if (auto* md = std::get_if<log::Metadata>(&*rec)) {
      if (callbacks_.metadata) callbacks_.metadata(*md);
    } else if (auto* at = std::get_if<log::Attachment>(&*rec)) {
      if (callbacks_.attachment) callbacks_.attachment(at->name, at->media_type, at->log_time, at->create_time, at->data);
    }
  }
}

std::optional<log::Damage> FilteredReader::damage() const {
  if (stream_) return stream_->damage();
  return indexed_->damage();
}

uint64_t FilteredReader::damaged_chunks() const { return indexed_ ? indexed_->damaged_chunks() : (stream_->damage() ? 1 : 0); }

bool FilteredReader::read_in_full() const { return stream_ != nullptr; }

}  // namespace auvkit::tools

namespace auvkit::tools {

msg::InputDigest FilteredReader::input_digest() {
  msg::InputDigest d = input_.digest();
  if (!read_in_full()) {
    d.sha256.clear();
    d.size_bytes = input_.source().size();
  }
  return d;
}

}  // namespace auvkit::tools
