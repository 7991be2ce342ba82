// Recovery: rewrites the intact part of a damaged MCAP file as a new, valid, indexed file.
//
// Reads the input with StreamReader (so a pipe works) and re-writes every record before the damage:
// schemas, channels, messages (with their original times and sequence numbers), attachments and
// metadata. Chunking, compression, indexes and summary come from the WriterOptions; the input's profile
// is kept. Ids may be renumbered (identical schemas and channels merge).
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "core/io.h"
#include "log/records.h"
#include "log/stream_reader.h"
#include "log/writer.h"

namespace auvkit::log {

struct RecoverSummary {
  std::optional<Damage> damage;  // where the input stopped being readable; nullopt: it was intact
  uint64_t schemas = 0;
  uint64_t channels = 0;
  uint64_t messages = 0;
  uint64_t attachments = 0;
  uint64_t metadata = 0;
  uint64_t chunks = 0;          // input chunks read whole
  uint64_t bytes_read = 0;      // input bytes up to the damage (or the whole file)
  uint64_t input_messages = 0;  // messages the input's summary promised, when it has statistics

  bool intact() const { return !damage.has_value(); }
  // "kept 1200 messages, 3 channels, ...; input damaged at byte 123: ..."
  std::string brief() const;
};

// Throws core::InputError when the input is not MCAP at all (bad magic), and what the sink throws.
// Closes the writer; committing the sink stays with the caller.
RecoverSummary recover(core::ByteSource& in, core::ByteSink& out, WriterOptions options = {},
                       ReaderOptions reader_options = {});

}  // namespace auvkit::log
