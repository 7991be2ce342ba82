// MCAP records as plain values: the vocabulary shared by the writer and both readers.
//
// The layouts follow the MCAP specification (https://mcap.dev/spec, major version "0"): every record is
// <opcode u8><content length u64><content>, integers little-endian, strings and byte arrays prefixed by
// their length. One struct per record type; field names are the specification's.
//
// Spans (`Message::data`, `Attachment::data`, `Chunk::records`, `UnknownRecord::data`) point into the
// reader's buffers and stay valid only until the next call on that reader: copy what you keep.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

namespace auvkit::log {

// 0x89 "MCAP" '0' "\r\n": starts and ends every file. '0' is the major version.
inline constexpr std::array<std::byte, 8> kMagic = {std::byte{0x89}, std::byte{'M'}, std::byte{'C'},
                                                    std::byte{'A'},  std::byte{'P'}, std::byte{'0'},
                                                    std::byte{'\r'}, std::byte{'\n'}};

// Every record starts with an opcode byte and a u64 content length.
inline constexpr size_t kRecordPrefixBytes = 1 + 8;

enum class Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kAttachment = 0x09,
  kAttachmentIndex = 0x0A,
  kStatistics = 0x0B,
  kMetadata = 0x0C,
  kMetadataIndex = 0x0D,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// "Header", "Chunk", ... for messages; "opcode 0x42" for opcodes MCAP does not define.
std::string opcode_name(uint8_t opcode);
// True for 0x01..0x0F, the opcodes the specification defines.
constexpr bool is_known_opcode(uint8_t opcode) { return opcode >= 0x01 && opcode <= 0x0F; }

enum class Compression { kNone, kLz4, kZstd };
// The chunk `compression` string: "" (none), "lz4" (LZ4 frame format) or "zstd".
std::string_view compression_name(Compression compression);
// Accepts "none", "" , "lz4", "zstd"; throws core::UsageError naming the value and the choices otherwise.
Compression parse_compression(std::string_view name);

struct Header {
  std::string profile;
  std::string library;
  bool operator==(const Header&) const = default;
};

struct Footer {
  uint64_t summary_start = 0;         // 0: no summary section
  uint64_t summary_offset_start = 0;  // 0: no summary offset section
  uint32_t summary_crc = 0;           // CRC32 from summary_start through summary_offset_start; 0 = none
  bool operator==(const Footer&) const = default;
};

struct Schema {
  uint16_t id = 0;  // never 0 in a valid file (0 means "no schema" in a Channel)
  std::string name;
  std::string encoding;  // "protobuf" for auvkit files
  std::vector<std::byte> data;
  bool operator==(const Schema&) const = default;
};

struct Channel {
  uint16_t id = 0;
  uint16_t schema_id = 0;  // 0: messages have no schema
  std::string topic;
  std::string message_encoding;
  std::map<std::string, std::string> metadata;
  bool operator==(const Channel&) const = default;
};

struct Message {
  uint16_t channel_id = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0;      // ns since the Unix epoch
  uint64_t publish_time = 0;  // ns since the Unix epoch
  std::span<const std::byte> data;
};

// A Chunk's fields; `records` is the (possibly compressed) payload.
struct Chunk {
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  uint64_t uncompressed_size = 0;
  uint32_t uncompressed_crc = 0;  // 0: no CRC
  std::string compression;
  std::span<const std::byte> records;
};

struct MessageIndex {
  uint16_t channel_id = 0;
  // (log_time, offset of the Message record from the start of the uncompressed chunk records)
  std::vector<std::pair<uint64_t, uint64_t>> records;
  bool operator==(const MessageIndex&) const = default;
};

struct ChunkIndex {
  uint64_t message_start_time = 0;
  uint64_t message_end_time = 0;
  uint64_t chunk_start_offset = 0;  // file offset of the Chunk record's opcode
  uint64_t chunk_length = 0;        // whole Chunk record, opcode and length included
  // channel id -> file offset of that channel's MessageIndex record. Empty: no message index.
  std::map<uint16_t, uint64_t> message_index_offsets;
  uint64_t message_index_length = 0;  // bytes of all MessageIndex records after the chunk
  std::string compression;
  uint64_t compressed_size = 0;
  uint64_t uncompressed_size = 0;
  bool operator==(const ChunkIndex&) const = default;
};

struct Attachment {
  uint64_t log_time = 0;
  uint64_t create_time = 0;
  std::string name;
  std::string media_type;
  std::span<const std::byte> data;
  uint32_t crc = 0;  // CRC32 of the fields before it; 0 = none
};

struct AttachmentIndex {
  uint64_t offset = 0;  // file offset of the Attachment record
  uint64_t length = 0;  // whole record, opcode and length included
  uint64_t log_time = 0;
  uint64_t create_time = 0;
  uint64_t data_size = 0;
  std::string name;
  std::string media_type;
  bool operator==(const AttachmentIndex&) const = default;
};

struct Statistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t attachment_count = 0;
  uint32_t metadata_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;  // 0 when there are no messages
  uint64_t message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
  bool operator==(const Statistics&) const = default;
};

struct Metadata {
  std::string name;
  std::map<std::string, std::string> metadata;
  bool operator==(const Metadata&) const = default;
};

struct MetadataIndex {
  uint64_t offset = 0;
  uint64_t length = 0;
  std::string name;
  bool operator==(const MetadataIndex&) const = default;
};

struct SummaryOffset {
  uint8_t group_opcode = 0;
  uint64_t group_start = 0;
  uint64_t group_length = 0;
  bool operator==(const SummaryOffset&) const = default;
};

struct DataEnd {
  uint32_t data_section_crc = 0;  // CRC32 of every byte before this record (magic included); 0 = none
  bool operator==(const DataEnd&) const = default;
};

// A record whose opcode MCAP does not define (only yielded with ReaderOptions::skip_unknown_records).
struct UnknownRecord {
  uint8_t opcode = 0;
  std::span<const std::byte> data;
};

using Record =
    std::variant<Header, Footer, Schema, Channel, Message, Chunk, MessageIndex, ChunkIndex, Attachment,
                 AttachmentIndex, Statistics, Metadata, MetadataIndex, SummaryOffset, DataEnd, UnknownRecord>;

// The record's type name as in the specification ("Header", "MessageIndex", ...).
std::string_view record_type_name(const Record& record);

// One message as a reader hands it out. Pointers and span point into the reader and stay valid until the
// next call on it; `channel` is never null; `schema` is null when the channel has no schema (id 0) or
// its schema was never defined.
struct MessageView {
  const Channel* channel = nullptr;
  const Schema* schema = nullptr;
  uint32_t sequence = 0;
  uint64_t log_time = 0;
  uint64_t publish_time = 0;
  std::span<const std::byte> data;
  uint64_t offset = 0;  // file offset of the Message record, or of the Chunk holding it
};

// Where a file stops being readable: the offset of the first byte of the first damaged or missing record
// (a truncated record's start, a chunk whose CRC fails), and what was wrong.
struct Damage {
  uint64_t offset = 0;
  std::string what;
  bool operator==(const Damage&) const = default;
};

// "at byte 1234: chunk CRC mismatch" for messages.
std::string to_string(const Damage& damage);

}  // namespace auvkit::log
