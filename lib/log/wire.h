// Byte-level encoding and decoding of MCAP records (internal to lib/log).
//
// Encoding appends whole records (<opcode><u64 length><content>) to a Buffer. Decoding takes a record's
// content and is bounds-checked field by field: a field running past the content throws ParseError,
// which the readers turn into Damage. Bytes after the last known field are ignored, as the specification
// asks ("records may be extended by adding new fields at the end").
#pragma once

#include <bit>
#include <cstring>
#include <stdexcept>
#include <string>
#include <string_view>

#include "log/buffer.h"
#include "log/records.h"

namespace auvkit::log::wire {

class ParseError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

template <typename T>
inline T load_le(const std::byte* p) {
  T v;
  std::memcpy(&v, p, sizeof v);
  if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
    if constexpr (sizeof(T) == 2) v = static_cast<T>(__builtin_bswap16(v));
    if constexpr (sizeof(T) == 4) v = static_cast<T>(__builtin_bswap32(v));
    if constexpr (sizeof(T) == 8) v = static_cast<T>(__builtin_bswap64(v));
  }
  return v;
}

template <typename T>
inline void store_le(std::byte* p, T v) {
  if constexpr (std::endian::native == std::endian::big && sizeof(T) > 1) {
    if constexpr (sizeof(T) == 2) v = static_cast<T>(__builtin_bswap16(v));
    if constexpr (sizeof(T) == 4) v = static_cast<T>(__builtin_bswap32(v));
    if constexpr (sizeof(T) == 8) v = static_cast<T>(__builtin_bswap64(v));
  }
  std::memcpy(p, &v, sizeof v);
}

// Reads the fields of one record's content.
class Parser {
 public:
  explicit Parser(std::span<const std::byte> content)
      : begin_(content.data()), p_(content.data()), end_(content.data() + content.size()) {}

  uint8_t u8() { return fixed<uint8_t>(); }
  uint16_t u16() { return fixed<uint16_t>(); }
  uint32_t u32() { return fixed<uint32_t>(); }
  uint64_t u64() { return fixed<uint64_t>(); }
  std::span<const std::byte> bytes(uint64_t n, const char* field) {
    if (n > remaining()) fail(field);
    std::span<const std::byte> s(p_, static_cast<size_t>(n));
    p_ += n;
    return s;
  }
  std::span<const std::byte> bytes_u32(const char* field) { return bytes(u32(), field); }
  std::span<const std::byte> bytes_u64(const char* field) { return bytes(u64(), field); }
  std::string_view string_view(const char* field) {
    auto s = bytes_u32(field);
    return {reinterpret_cast<const char*>(s.data()), s.size()};
  }
  std::string string(const char* field) { return std::string(string_view(field)); }
  std::map<std::string, std::string> string_map(const char* field);
  std::map<uint16_t, uint64_t> u16_u64_map(const char* field);
  std::span<const std::byte> rest() {
    std::span<const std::byte> s(p_, static_cast<size_t>(end_ - p_));
    p_ = end_;
    return s;
  }
  size_t position() const { return static_cast<size_t>(p_ - begin_); }
  size_t remaining() const { return static_cast<size_t>(end_ - p_); }

  [[noreturn]] void fail(const char* field) const;

 private:
  template <typename T>
  T fixed() {
    if (remaining() < sizeof(T)) fail("fixed-width field");
    T v = load_le<T>(p_);
    p_ += sizeof(T);
    return v;
  }

  const std::byte* begin_;
  const std::byte* p_;
  const std::byte* end_;
};

// Message content: channel_id u16, sequence u32, log_time u64, publish_time u64, data (the rest).
inline constexpr size_t kMessageFixedBytes = 2 + 4 + 8 + 8;

inline Message parse_message(std::span<const std::byte> content) {
  if (content.size() < kMessageFixedBytes) throw ParseError("Message record shorter than its 22 fixed bytes");
  const std::byte* p = content.data();
  Message m;
  m.channel_id = load_le<uint16_t>(p);
  m.sequence = load_le<uint32_t>(p + 2);
  m.log_time = load_le<uint64_t>(p + 6);
  m.publish_time = load_le<uint64_t>(p + 14);
  m.data = content.subspan(kMessageFixedBytes);
  return m;
}

Header parse_header(std::span<const std::byte> content);
Footer parse_footer(std::span<const std::byte> content);
Schema parse_schema(std::span<const std::byte> content);
Channel parse_channel(std::span<const std::byte> content);
Chunk parse_chunk(std::span<const std::byte> content);
MessageIndex parse_message_index(std::span<const std::byte> content);
ChunkIndex parse_chunk_index(std::span<const std::byte> content);
// `crc_covered` receives the number of content bytes the attachment CRC covers (the fields before it).
Attachment parse_attachment(std::span<const std::byte> content, size_t* crc_covered = nullptr);
AttachmentIndex parse_attachment_index(std::span<const std::byte> content);
Statistics parse_statistics(std::span<const std::byte> content);
Metadata parse_metadata(std::span<const std::byte> content);
MetadataIndex parse_metadata_index(std::span<const std::byte> content);
SummaryOffset parse_summary_offset(std::span<const std::byte> content);
DataEnd parse_data_end(std::span<const std::byte> content);
// Any record by opcode; unknown opcodes give UnknownRecord.
Record parse_record(uint8_t opcode, std::span<const std::byte> content);

// Appends records to a buffer.
class Encoder {
 public:
  explicit Encoder(Buffer& out) : out_(out) {}

  // Starts a record; end_record() patches its content length.
  void begin_record(Opcode opcode) {
    record_start_ = out_.size();
    u8(static_cast<uint8_t>(opcode));
    u64(0);
  }
  void end_record() {
    store_le<uint64_t>(out_.data() + record_start_ + 1, out_.size() - record_start_ - kRecordPrefixBytes);
  }

  void u8(uint8_t v) { fixed(v); }
  void u16(uint16_t v) { fixed(v); }
  void u32(uint32_t v) { fixed(v); }
  void u64(uint64_t v) { fixed(v); }
  void raw(std::span<const std::byte> bytes) { out_.append(bytes); }
  void string(std::string_view s);
  void bytes_u32(std::span<const std::byte> bytes);
  void bytes_u64(std::span<const std::byte> bytes);
  void string_map(const std::map<std::string, std::string>& map);
  void u16_u64_map(const std::map<uint16_t, uint64_t>& map);

 private:
  template <typename T>
  void fixed(T v) {
    size_t at = out_.size();
    out_.resize(at + sizeof(T));
    store_le<T>(out_.data() + at, v);
  }

  Buffer& out_;
  size_t record_start_ = 0;
};

void append_record(Buffer& out, const Header& r);
void append_record(Buffer& out, const Footer& r);
void append_record(Buffer& out, const Schema& r);
void append_record(Buffer& out, const Channel& r);
void append_record(Buffer& out, const MessageIndex& r);
void append_record(Buffer& out, const ChunkIndex& r);
void append_record(Buffer& out, const AttachmentIndex& r);
void append_record(Buffer& out, const Statistics& r);
void append_record(Buffer& out, const Metadata& r);
void append_record(Buffer& out, const MetadataIndex& r);
void append_record(Buffer& out, const SummaryOffset& r);
void append_record(Buffer& out, const DataEnd& r);

// A whole Message record (the writer's hot path: one resize, five stores, one copy).
inline void append_message(Buffer& out, uint16_t channel_id, uint32_t sequence, uint64_t log_time,
                           uint64_t publish_time, std::span<const std::byte> data) {
  size_t at = out.size();
  out.resize(at + kRecordPrefixBytes + kMessageFixedBytes + data.size());
  std::byte* p = out.data() + at;
  p[0] = std::byte{static_cast<uint8_t>(Opcode::kMessage)};
  store_le<uint64_t>(p + 1, kMessageFixedBytes + data.size());
  store_le<uint16_t>(p + 9, channel_id);
  store_le<uint32_t>(p + 11, sequence);
  store_le<uint64_t>(p + 15, log_time);
  store_le<uint64_t>(p + 23, publish_time);
  if (!data.empty()) std::memcpy(p + 31, data.data(), data.size());
}

// The fields of a Chunk record before its payload: everything but the records bytes themselves, so the
// writer can emit a compressed payload without copying it behind the header.
void append_chunk_prefix(Buffer& out, const Chunk& chunk, uint64_t records_size);
// The fields of an Attachment record before its data, and its CRC after it.
void append_attachment_prefix(Buffer& out, uint64_t log_time, uint64_t create_time, std::string_view name,
                              std::string_view media_type, uint64_t data_size);

}  // namespace auvkit::log::wire
