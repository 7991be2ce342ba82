#include "log/stream_reader.h"

#include <algorithm>
#include <cstring>

#include "core/error.h"
#include "log/buffer.h"
#include "log/compression.h"
#include "log/crc32.h"
#include "log/wire.h"

namespace auvkit::log {
namespace {
// Footer content: summary_start u64, summary_offset_start u64, summary_crc u32. The summary CRC covers
// the footer up to its CRC field.
constexpr size_t kFooterCrcCovered = kRecordPrefixBytes + 8 + 8;
}  // namespace

struct StreamReader::Impl {
  enum class Section { kHeader, kData, kSummary, kTrailer, kDone };
  enum class Kind { kNone, kMessage, kRecord };

  core::ByteSource& source;
  ReaderOptions options;
  std::optional<uint64_t> source_size;  // known for seekable sources: lets a bad length fail early

  // Raw input: bytes [in_pos, in.size()) of `in` are unread; in[0] is at file offset in_offset.
  Buffer in;
  size_t in_pos = 0;
  uint64_t in_offset = 0;
  bool eof = false;

  // The chunk being expanded. Its records live in `chunk_buffer` (compressed chunks) or in `in`
  // (uncompressed ones, read in place), and `in` is not compacted until the chunk is done.
  ChunkDecompressor decompressor;
  Buffer chunk_buffer;
  std::span<const std::byte> chunk_records;
  size_t chunk_pos = 0;
  bool in_chunk = false;
  uint64_t chunk_offset = 0;
  uint64_t chunks_read = 0;
  std::vector<uint16_t> chunk_defined_channels;  // pre-scan scratch

  Section section = Section::kHeader;
  uint32_t data_crc = 0;
  uint32_t summary_crc = 0;
  uint64_t summary_start = 0;
  std::optional<Damage> damage;
  bool complete = false;

  // The record last produced by advance().
  Message message;
  Record record;
  uint64_t record_offset = 0;
  bool record_in_chunk = false;

  std::optional<Header> header;
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<const Schema*> schema_by_id;
  std::vector<const Channel*> channel_by_id;
  std::vector<Metadata> metadata;
  std::optional<Statistics> statistics;
  size_t max_buffered = 0;

  Impl(core::ByteSource& s, ReaderOptions o) : source(s), options(o) {
    if (options.read_block_bytes < 4096) options.read_block_bytes = 4096;
    if (source.seekable()) refresh_source_size();
  }

  void refresh_source_size() {
    try {
      source_size = source.size();
    } catch (const core::InputError&) {
      source_size.reset();  // size unknown after all: lengths are then checked by reading
    }
  }
  uint64_t remaining_in_source(uint64_t at) const { return *source_size - std::min(at, *source_size); }

  uint64_t offset() const { return in_offset + in_pos; }
  size_t available() const { return in.size() - in_pos; }

  void note_memory() { max_buffered = std::max(max_buffered, in.capacity() + chunk_buffer.capacity()); }

  // Makes at least n unread bytes available, reading from the source; false if it ends first. Moves the
  // unread tail to the front, which invalidates spans into `in`: only called between records.
  bool fill(size_t n) {
    if (available() >= n) return true;
    if (eof) return false;
    if (in_pos > 0) {
      size_t keep = available();
      if (keep > 0) std::memmove(in.data(), in.data() + in_pos, keep);
      in_offset += in_pos;
      in_pos = 0;
      in.resize(keep);
    }
    // Slack beyond n so that chunks a little larger than the last do not each cost a reallocation.
    if (in.capacity() < n) {
      in.reserve(std::max(n + n / 16, options.read_block_bytes));
    } else if (in.capacity() < options.read_block_bytes) {
      in.reserve(options.read_block_bytes);
    }
    while (in.size() < n) {
      size_t old = in.size();
      in.resize(in.capacity());
      size_t got = source.read(in.data() + old, in.capacity() - old);
      in.resize(old + got);
      if (got == 0) {
        eof = true;
        break;
      }
    }
    note_memory();
    return in.size() >= n;
  }

  Kind fail(uint64_t at, std::string what) {
    damage = Damage{at, std::move(what)};
    in_chunk = false;
    section = Section::kDone;
    return Kind::kNone;
  }

  const Schema* schema_for(uint16_t id) const {
    return id < schema_by_id.size() ? schema_by_id[id] : nullptr;
  }

  void register_schema(const Schema& s) {
    if (s.id == 0) return;  // "a Schema record with an id of zero is invalid and should be ignored"
    auto [it, inserted] = schemas.insert_or_assign(s.id, s);
    if (schema_by_id.size() <= s.id) schema_by_id.resize(s.id + 1u, nullptr);
    schema_by_id[s.id] = &it->second;
  }

  void register_channel(const Channel& c) {
    auto [it, inserted] = channels.insert_or_assign(c.id, c);
    if (channel_by_id.size() <= c.id) channel_by_id.resize(c.id + 1u, nullptr);
    channel_by_id[c.id] = &it->second;
  }

  bool channel_known(uint16_t id) const { return id < channel_by_id.size() && channel_by_id[id] != nullptr; }

  // Checks a chunk's records before any is returned, so a chunk is delivered whole or not at all:
  // framing within the chunk, only Schema/Channel/Message inside, every field of schemas and channels,
  // and every message on a channel defined before it.
  std::string prescan_chunk(std::span<const std::byte> records) {
    chunk_defined_channels.clear();
    size_t pos = 0;
    while (pos < records.size()) {
      if (records.size() - pos < kRecordPrefixBytes) {
        return "chunk records end inside a record's opcode and length (at byte " + std::to_string(pos) + ")";
      }
      uint8_t opcode = static_cast<uint8_t>(records[pos]);
      uint64_t length = wire::load_le<uint64_t>(records.data() + pos + 1);
      if (length > records.size() - pos - kRecordPrefixBytes) {
        return "record at byte " + std::to_string(pos) + " of the chunk runs past its end";
      }
      auto content = records.subspan(pos + kRecordPrefixBytes, static_cast<size_t>(length));
      switch (static_cast<Opcode>(opcode)) {
        case Opcode::kMessage: {
          if (content.size() < wire::kMessageFixedBytes) return "Message record in chunk is too short";
          uint16_t channel = wire::load_le<uint16_t>(content.data());
          if (!channel_known(channel) &&
              std::find(chunk_defined_channels.begin(), chunk_defined_channels.end(), channel) ==
                  chunk_defined_channels.end()) {
            return "message on channel " + std::to_string(channel) + ", which no Channel record defines";
          }
          break;
        }
        case Opcode::kChannel:
          try {
            chunk_defined_channels.push_back(wire::parse_channel(content).id);
          } catch (const wire::ParseError& e) {
            return std::string("Channel record in chunk: ") + e.what();
          }
          break;
        case Opcode::kSchema:
          try {
            wire::parse_schema(content);
          } catch (const wire::ParseError& e) {
            return std::string("Schema record in chunk: ") + e.what();
          }
          break;
        default:
          if (is_known_opcode(opcode)) return opcode_name(opcode) + " record inside a chunk";
          if (!options.skip_unknown_records) return "unknown " + opcode_name(opcode) + " inside a chunk";
          break;
      }
      pos += kRecordPrefixBytes + static_cast<size_t>(length);
    }
    return {};
  }

  // The next record inside the open chunk (already validated by prescan_chunk).
  Kind next_in_chunk() {
    uint8_t opcode = static_cast<uint8_t>(chunk_records[chunk_pos]);
    uint64_t length = wire::load_le<uint64_t>(chunk_records.data() + chunk_pos + 1);
    auto content = chunk_records.subspan(chunk_pos + kRecordPrefixBytes, static_cast<size_t>(length));
    chunk_pos += kRecordPrefixBytes + static_cast<size_t>(length);
    record_offset = chunk_offset;
    record_in_chunk = true;
    if (opcode == static_cast<uint8_t>(Opcode::kMessage)) {
      message = wire::parse_message(content);
      return Kind::kMessage;
    }
    try {
      record = wire::parse_record(opcode, content);
    } catch (const wire::ParseError& e) {
      return fail(chunk_offset, std::string("chunk: ") + e.what());
    }
    if (auto* s = std::get_if<Schema>(&record)) register_schema(*s);
    if (auto* c = std::get_if<Channel>(&record)) register_channel(*c);
    return Kind::kRecord;
  }

  Kind open_chunk(std::span<const std::byte> whole, std::span<const std::byte> content, uint64_t at) {
    Chunk chunk;
    try {
      chunk = wire::parse_chunk(content);
    } catch (const wire::ParseError& e) {
      return fail(at, std::string("Chunk record malformed: ") + e.what());
    }
    std::span<const std::byte> records;
    std::optional<uint32_t> records_crc;
    std::string error = decode_chunk(chunk, decompressor, chunk_buffer, options.validate_crcs,
                                     options.max_record_bytes, &records, &records_crc);
    note_memory();
    if (!error.empty()) return fail(at, "chunk: " + error);
    error = prescan_chunk(records);
    if (!error.empty()) return fail(at, "chunk: " + error);
    if (options.validate_crcs) {
      if (records_crc && chunk.compression.empty()) {
        // The records were just hashed for the chunk CRC: fold that in instead of hashing them again.
        size_t records_at = static_cast<size_t>(chunk.records.data() - whole.data());
        data_crc = crc32_update(data_crc, whole.data(), records_at);
        data_crc = crc32_combine(data_crc, *records_crc, records.size());
        size_t after = records_at + records.size();
        data_crc = crc32_update(data_crc, whole.data() + after, whole.size() - after);
      } else {
        data_crc = crc32_update(data_crc, whole);
      }
    }
    ++chunks_read;
    chunk_records = records;
    chunk_pos = 0;
    in_chunk = true;
    chunk_offset = at;
    record_offset = at;
    record_in_chunk = false;
    if (options.emit_chunk_records) {
      record = std::move(chunk);
      return Kind::kRecord;
    }
    return Kind::kNone;  // caller continues with the first inner record
  }

  Kind read_trailer() {
    uint64_t at = offset();
    if (!fill(kMagic.size())) return fail(at, "file ends inside the trailing magic (truncated)");
    if (std::memcmp(in.data() + in_pos, kMagic.data(), kMagic.size()) != 0) {
      return fail(at, "bad trailing magic after the Footer");
    }
    in_pos += kMagic.size();
    section = Section::kDone;
    complete = true;
    return Kind::kNone;
  }

  Kind finish_footer(std::span<const std::byte> whole, const Footer& footer, uint64_t at) {
    // Without a DataEnd there is no telling where a summary began; the footer is taken as it is.
    if (section == Section::kSummary) {
      if (footer.summary_start != 0 && footer.summary_start != summary_start) {
        return fail(at, "Footer summary_start " + std::to_string(footer.summary_start) +
                            " does not match the summary section at " + std::to_string(summary_start));
      }
      if (options.validate_crcs && footer.summary_crc != 0) {
        uint32_t crc = footer.summary_start != 0 ? summary_crc : 0;
        crc = crc32_update(crc, whole.data(), kFooterCrcCovered);
        if (crc != footer.summary_crc) {
          return fail(footer.summary_start != 0 ? summary_start : at, "summary CRC mismatch");
        }
      }
    }
    section = Section::kTrailer;
    return Kind::kRecord;
  }

  Kind advance() {
    for (;;) {
      if (in_chunk) {
        if (chunk_pos < chunk_records.size()) return next_in_chunk();
        in_chunk = false;
      }
      if (section == Section::kTrailer) return read_trailer();
      if (section == Section::kDone) return Kind::kNone;

      uint64_t at = offset();
      if (!fill(kRecordPrefixBytes)) {
        if (available() > 0) return fail(at, "file ends inside a record's opcode and length (truncated)");
        if (section == Section::kHeader) return fail(at, "file ends after the magic, before the Header");
        return fail(at, section == Section::kData
                            ? "file ends in the data section (truncated, no DataEnd)"
                            : "file ends in the summary section (truncated, no Footer)");
      }
      const std::byte* p = in.data() + in_pos;
      uint8_t opcode = static_cast<uint8_t>(p[0]);
      uint64_t length = wire::load_le<uint64_t>(p + 1);
      if (opcode == 0 || (!is_known_opcode(opcode) && !options.skip_unknown_records)) {
        return fail(at,
                    "unknown " + opcode_name(opcode) + " (corrupt data or an extension this reader rejects)");
      }
      if (length > options.max_record_bytes) {
        return fail(at, opcode_name(opcode) + " record claims " + std::to_string(length) +
                            " bytes, more than the limit of " + std::to_string(options.max_record_bytes));
      }
      const uint64_t total = kRecordPrefixBytes + length;
      if (source_size && total > remaining_in_source(at)) {
        // The file may have grown since (a recording still being written): ask again before judging.
        refresh_source_size();
        if (total > remaining_in_source(at)) {
          return fail(at, opcode_name(opcode) + " record of " + std::to_string(total) +
                              " bytes runs past the end (" + std::to_string(remaining_in_source(at)) +
                              " bytes left; truncated)");
        }
      }
      if (!fill(static_cast<size_t>(total))) {
        return fail(at, opcode_name(opcode) + " record of " + std::to_string(total) +
                            " bytes is truncated: the file ends after " + std::to_string(available()));
      }
      std::span<const std::byte> whole(in.data() + in_pos, static_cast<size_t>(total));
      auto content = whole.subspan(kRecordPrefixBytes);
      in_pos += static_cast<size_t>(total);
      record_offset = at;
      record_in_chunk = false;

      if (section == Section::kHeader) {
        if (opcode != static_cast<uint8_t>(Opcode::kHeader)) {
          return fail(at, "first record is " + opcode_name(opcode) + ", not a Header");
        }
        try {
          header = wire::parse_header(content);
        } catch (const wire::ParseError& e) {
          return fail(at, std::string("Header malformed: ") + e.what());
        }
        if (options.validate_crcs) data_crc = crc32_update(data_crc, whole);
        section = Section::kData;
        record = *header;
        return Kind::kRecord;
      }

      if (opcode == static_cast<uint8_t>(Opcode::kChunk) && section == Section::kData) {
        Kind kind = open_chunk(whole, content, at);
        if (kind == Kind::kNone && !damage) continue;
        return kind;
      }

      if (opcode == static_cast<uint8_t>(Opcode::kMessage)) {
        if (content.size() < wire::kMessageFixedBytes) return fail(at, "Message record is too short");
        message = wire::parse_message(content);
        if (!channel_known(message.channel_id)) {
          return fail(at, "message on channel " + std::to_string(message.channel_id) +
                              ", which no Channel record defines");
        }
        if (section == Section::kData && options.validate_crcs) data_crc = crc32_update(data_crc, whole);
        if (section == Section::kSummary && options.validate_crcs)
          summary_crc = crc32_update(summary_crc, whole);
        return Kind::kMessage;
      }

      try {
        record = wire::parse_record(opcode, content);
      } catch (const wire::ParseError& e) {
        return fail(at, opcode_name(opcode) + " record malformed: " + e.what());
      }

      if (auto* footer = std::get_if<Footer>(&record)) return finish_footer(whole, *footer, at);

      if (section == Section::kData) {
        if (auto* end = std::get_if<DataEnd>(&record)) {
          if (options.validate_crcs && end->data_section_crc != 0 && end->data_section_crc != data_crc) {
            return fail(at, "data section CRC mismatch: some byte before this DataEnd is corrupt");
          }
          section = Section::kSummary;
          summary_start = at + total;
          return Kind::kRecord;
        }
        if (options.validate_crcs) data_crc = crc32_update(data_crc, whole);
      } else if (options.validate_crcs) {
        summary_crc = crc32_update(summary_crc, whole);
      }

      if (auto* s = std::get_if<Schema>(&record)) {
        register_schema(*s);
      } else if (auto* c = std::get_if<Channel>(&record)) {
        register_channel(*c);
      } else if (auto* m = std::get_if<Metadata>(&record)) {
        metadata.push_back(*m);
      } else if (auto* st = std::get_if<Statistics>(&record)) {
        statistics = *st;
      } else if (auto* a = std::get_if<Attachment>(&record)) {
        if (options.validate_crcs && a->crc != 0) {
          size_t covered = 0;
          wire::parse_attachment(content, &covered);
          if (crc32(content.first(covered)) != a->crc)
            return fail(at, "attachment '" + a->name + "': CRC mismatch");
        }
      }
      return Kind::kRecord;
    }
  }
};

StreamReader::StreamReader(core::ByteSource& source, ReaderOptions options)
    : impl_(std::make_unique<Impl>(source, options)) {
  auto& d = *impl_;
  if (!d.fill(kMagic.size())) {
    if (d.available() == 0) throw core::InputError(source.name(), 0, "empty input, not an MCAP file");
    if (std::memcmp(d.in.data(), kMagic.data(), d.available()) == 0) {
      throw core::InputError(source.name(), 0, "file ends inside the MCAP magic (truncated)");
    }
    throw core::InputError(source.name(), 0, "not an MCAP file (bad magic)");
  }
  if (std::memcmp(d.in.data(), kMagic.data(), kMagic.size()) != 0) {
    throw core::InputError(source.name(), 0, "not an MCAP file (bad magic)");
  }
  if (d.options.validate_crcs) d.data_crc = crc32_update(0, kMagic.data(), kMagic.size());
  d.in_pos = kMagic.size();
}

StreamReader::~StreamReader() = default;

std::optional<Record> StreamReader::next_record() {
  auto& d = *impl_;
  switch (d.advance()) {
    case Impl::Kind::kNone:
      return std::nullopt;
    case Impl::Kind::kMessage:
      return Record{d.message};
    case Impl::Kind::kRecord:
      break;
  }
  return std::move(d.record);
}

bool StreamReader::next_message(MessageView& view) {
  auto& d = *impl_;
  for (;;) {
    Impl::Kind kind = d.advance();
    if (kind == Impl::Kind::kNone) return false;
    if (kind != Impl::Kind::kMessage) continue;
    const Message& m = d.message;
    view.channel = d.channel_by_id[m.channel_id];  // prescan / advance guarantee it exists
    view.schema = d.schema_for(view.channel->schema_id);
    view.sequence = m.sequence;
    view.log_time = m.log_time;
    view.publish_time = m.publish_time;
    view.data = m.data;
    view.offset = d.record_offset;
    return true;
  }
}

const std::optional<Header>& StreamReader::header() const { return impl_->header; }
const std::map<uint16_t, Schema>& StreamReader::schemas() const { return impl_->schemas; }
const std::map<uint16_t, Channel>& StreamReader::channels() const { return impl_->channels; }
const std::vector<Metadata>& StreamReader::metadata() const { return impl_->metadata; }
const std::optional<Statistics>& StreamReader::statistics() const { return impl_->statistics; }
const std::optional<Damage>& StreamReader::damage() const { return impl_->damage; }
bool StreamReader::complete() const { return impl_->complete; }
uint64_t StreamReader::record_offset() const { return impl_->record_offset; }
bool StreamReader::record_in_chunk() const { return impl_->record_in_chunk; }
uint64_t StreamReader::data_end_offset() const { return impl_->summary_start; }
uint64_t StreamReader::position() const { return impl_->offset(); }
uint64_t StreamReader::chunks_read() const { return impl_->chunks_read; }
size_t StreamReader::max_buffered_bytes() const { return impl_->max_buffered; }
const ReaderOptions& StreamReader::options() const { return impl_->options; }

}  // namespace auvkit::log
