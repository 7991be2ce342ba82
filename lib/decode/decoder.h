// Native-format decoders behind one registry (STYLE.md §4, §5): each has a string id ("nav.nmea", later
// "xtf", "gsf"), a one-line description, its option table, its capabilities and docs page, a probe that
// recognises the format from the first bytes of the content (never the file name), and a factory.
//
//   const auto& reg = decode::registry();
//   auto head = decode::read_head(source);                  // up to kProbeBytes
//   auto matches = reg.probe(head);                         // best first
//   decode::PrefixSource replay(std::move(head), source);   // the head, then the rest
//   auto decoder = matches.front().decoder->create(replay, context);
//   while (decoder->decode_next(sink)) {}                   // one record at a time, bounded memory
//
// A decoder streams: it reads its ByteSource incrementally, writes protobuf messages (auvkit / foxglove
// schemas) to a MessageSink, and holds at most a small window. A damaged record (bad checksum, cut-off
// line, unparseable field) is counted and reported with its offset through context.summary->skipped()
// and skipped; every good record is kept. Only an input that cannot be decoded at all throws
// core::InputError (or core::UsageError for options that cannot apply to it).
// docs/extending/decoder.md says how to add one.
#pragma once

#include <google/protobuf/message.h>

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "core/io.h"
#include "core/options.h"
#include "core/summary.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"

namespace auvkit::decode {

// How sure a probe is that the bytes are its format. The registry picks the highest; ties go to the
// decoder registered first.
enum class Confidence : int {
  kNone = 0,     // not this format
  kLow = 1,      // could be (a generic reader whose defaults would work: nav.csv)
  kMedium = 2,   // the structure fits, no signature (a header-less log)
  kHigh = 3,     // a signature or several records check out
  kCertain = 4,  // an exact magic number or header line
};
std::string_view to_string(Confidence c);

// Bytes the tool reads for probing.
inline constexpr size_t kProbeBytes = size_t{64} << 10;

// Where decoded messages go: the one sink interface of the library (msg/proto_io.h).
using MessageSink = msg::MessageSink;

// A decoded message held in memory (tests, the tool's merge window).
struct HeldMessage {
  std::string topic;
  uint64_t log_time_ns = 0;
  std::unique_ptr<google::protobuf::Message> message;

  // The message as type M, or null when it is another type.
  template <class M>
  const M* as() const {
    return message && message->GetDescriptor() == M::descriptor() ? static_cast<const M*>(message.get())
                                                                  : nullptr;
  }
};

// Keeps copies of every message written, in order.
class CollectingSink final : public MessageSink {
 public:
  void write(std::string_view topic, uint64_t log_time_ns, const google::protobuf::Message& message) override;
  std::deque<HeldMessage>& messages() { return messages_; }
  const std::deque<HeldMessage>& messages() const { return messages_; }
  // Messages on `topic`.
  size_t count(std::string_view topic) const;

 private:
  std::deque<HeldMessage> messages_;
};

// What a decoder is given for one input.
struct DecodeContext {
  // The input's name for messages (the path as given, "-" for standard input).
  std::string file;
  // The run's option values; they must hold every key of the decoder's option table (Registry::options()).
  const core::OptionValues* options = nullptr;
  // Damaged records go to summary->skipped(file, offset, "<id>: line N: what"). Required.
  core::RunSummary* summary = nullptr;
  // Notes for the user that are not damage (a missing absolute time, a guessed date). May be empty.
  std::function<void(const std::string&)> warn;
  // Called once per sensor the input turns out to hold, with what the format says of its mounting (the
  // lever arm is usually unknown: extra["lever_arm"] = "unknown"). May be empty.
  std::function<void(const msg::SensorMounting&)> on_sensor;
};

// Per-input figures for the summary.
struct DecodeStats {
  uint64_t records = 0;   // good input records decoded (lines, sentences, datagrams)
  uint64_t skipped = 0;   // damaged records skipped (each also reported to the summary)
  uint64_t ignored = 0;   // good records of kinds the decoder does not map (counted in `types` too)
  uint64_t messages = 0;  // messages written
  std::optional<uint64_t> first_ns, last_ns;  // log-time span of the messages written
  std::map<std::string, uint64_t> types;      // good records per kind ("GGA", "gnss", "velocity")

  nlohmann::ordered_json to_json() const;
};

class Decoder {
 public:
  virtual ~Decoder();
  Decoder(const Decoder&) = delete;
  Decoder& operator=(const Decoder&) = delete;

  // Decodes the next record (or a few) and writes its messages to `out`. Returns false once the input is
  // exhausted and everything is written; true means "call again". Damaged records are counted and
  // reported, never thrown.
  virtual bool decode_next(MessageSink& out) = 0;

  const DecodeStats& stats() const { return stats_; }
  const std::string& id() const { return id_; }

 protected:
  Decoder(std::string id, DecodeContext context);

  // Counts a damaged record and reports it: "<id>: line <line>: <what>" at `offset` (line 0 = no line).
  void skip(uint64_t offset, uint64_t line, std::string_view what);
  // Counts a good record of kind `type`.
  void count(std::string_view type);
  void count_ignored(std::string_view type);
  // Writes and counts a message.
  void emit(MessageSink& out, std::string_view topic, uint64_t log_time_ns,
            const google::protobuf::Message& m);
  void warn(const std::string& text);
  // Announces a sensor (once per name).
  void sensor(const msg::SensorMounting& mounting);
  const core::OptionValues& options() const { return *context_.options; }
  const DecodeContext& context() const { return context_; }

 private:
  std::string id_;
  DecodeContext context_;
  DecodeStats stats_;
  std::vector<std::string> sensors_;
};

// One registry entry.
struct DecoderInfo {
  std::string id;           // "nav.hydroblock"; lower case, dotted; never reused
  std::string description;  // one line
  std::string docs;         // the docs page (and anchor) describing the mapping
  bool streams = true;      // one pass, memory bounded by a window, whatever the input's length
  // What it writes: "/nav/fix auvkit.PositionFix", one entry per topic.
  std::vector<std::string> topics;
  // Its options; keys are prefixed with the id ("nav.csv.time_column") and are set with --set.
  core::OptionTable options;
  // Looks at up to kProbeBytes of the start of the input (fewer for short inputs; the last line may be
  // cut). Must not throw.
  std::function<Confidence(std::span<const std::byte> head)> probe;
  // Creates a decoder reading `source` (which must outlive it) from its start.
  std::function<std::unique_ptr<Decoder>(core::ByteSource& source, const DecodeContext& context)> create;
};

class Registry {
 public:
  // Throws std::logic_error for a duplicate id or option key (a bug in the registration).
  void add(DecoderInfo info);
  const DecoderInfo* find(std::string_view id) const;
  const std::vector<DecoderInfo>& decoders() const { return decoders_; }
  std::vector<std::string> ids() const;
  // Every decoder's options in one table, for a tool's --set keys.
  const core::OptionTable& options() const { return options_; }

  struct Match {
    const DecoderInfo* decoder = nullptr;
    Confidence confidence = Confidence::kNone;
  };
  // Decoders whose probe recognises `head`, best first (ties in registration order).
  std::vector<Match> probe(std::span<const std::byte> head) const;

  // For --list --json: id, description, streams, docs, topics, options of every decoder.
  nlohmann::ordered_json to_json() const;
  // For --list: one line per decoder.
  std::string list_text() const;

 private:
  std::vector<DecoderInfo> decoders_;
  core::OptionTable options_;
};

// Every decoder auvkit has, registered by hand in registry.cpp (static initializers vanish from static
// libraries). Built on first use; thread-safe.
const Registry& registry();

// Reads up to `max_bytes` from the source's current position (fewer only at its end).
std::vector<std::byte> read_head(core::ByteSource& source, size_t max_bytes = kProbeBytes);

// Replays bytes already read from a source (the probed head), then continues with the source itself, so
// a pipe can be probed and still decoded from its first byte. Positions count from the head's start.
class PrefixSource final : public core::ByteSource {
 public:
  // `rest` must outlive this and be positioned just after `head`.
  PrefixSource(std::vector<std::byte> head, core::ByteSource& rest);
  size_t read(void* data, size_t size) override;
  uint64_t position() const override { return position_; }
  std::string name() const override { return rest_.name(); }

 private:
  std::vector<std::byte> head_;
  core::ByteSource& rest_;
  size_t head_pos_ = 0;
  uint64_t position_ = 0;
};

// Forwards every message to a function (adapters, filters, tests).
class FunctionSink final : public MessageSink {
 public:
  using Fn = std::function<void(std::string_view, uint64_t, const google::protobuf::Message&)>;
  explicit FunctionSink(Fn fn) : fn_(std::move(fn)) {}
  void write(std::string_view topic, uint64_t log_time_ns, const google::protobuf::Message& m) override {
    fn_(topic, log_time_ns, m);
  }

 private:
  Fn fn_;
};

}  // namespace auvkit::decode
