#include "log/wire.h"

namespace auvkit::log::wire {

void Parser::fail(const char* field) const {
  throw ParseError(std::string(field) + " runs past the end of its record (field at byte " +
                   std::to_string(position()) + " of " + std::to_string(end_ - begin_) + ")");
}

std::map<std::string, std::string> Parser::string_map(const char* field) {
  Parser entries(bytes_u32(field));
  std::map<std::string, std::string> map;
  while (entries.remaining() > 0) {
    std::string key = entries.string(field);
    map.insert_or_assign(std::move(key), entries.string(field));
  }
  return map;
}

std::map<uint16_t, uint64_t> Parser::u16_u64_map(const char* field) {
  auto raw = bytes_u32(field);
  if (raw.size() % 10 != 0) throw ParseError(std::string(field) + ": map length is not a multiple of 10");
  std::map<uint16_t, uint64_t> map;
  for (size_t i = 0; i < raw.size(); i += 10) {
    map.insert_or_assign(load_le<uint16_t>(raw.data() + i), load_le<uint64_t>(raw.data() + i + 2));
  }
  return map;
}

Header parse_header(std::span<const std::byte> content) {
  Parser p(content);
  Header h;
  h.profile = p.string("Header.profile");
  h.library = p.string("Header.library");
  return h;
}

Footer parse_footer(std::span<const std::byte> content) {
  Parser p(content);
  Footer f;
  f.summary_start = p.u64();
  f.summary_offset_start = p.u64();
  f.summary_crc = p.u32();
  return f;
}

Schema parse_schema(std::span<const std::byte> content) {
  Parser p(content);
  Schema s;
  s.id = p.u16();
  s.name = p.string("Schema.name");
  s.encoding = p.string("Schema.encoding");
  auto data = p.bytes_u32("Schema.data");
  s.data.assign(data.begin(), data.end());
  return s;
}

Channel parse_channel(std::span<const std::byte> content) {
  Parser p(content);
  Channel c;
  c.id = p.u16();
  c.schema_id = p.u16();
  c.topic = p.string("Channel.topic");
  c.message_encoding = p.string("Channel.message_encoding");
  c.metadata = p.string_map("Channel.metadata");
  return c;
}

Chunk parse_chunk(std::span<const std::byte> content) {
  Parser p(content);
  Chunk c;
  c.message_start_time = p.u64();
  c.message_end_time = p.u64();
  c.uncompressed_size = p.u64();
  c.uncompressed_crc = p.u32();
  c.compression = p.string("Chunk.compression");
  c.records = p.bytes_u64("Chunk.records");
  return c;
}

MessageIndex parse_message_index(std::span<const std::byte> content) {
  Parser p(content);
  MessageIndex m;
  m.channel_id = p.u16();
  auto raw = p.bytes_u32("MessageIndex.records");
  if (raw.size() % 16 != 0) throw ParseError("MessageIndex.records length is not a multiple of 16");
  m.records.reserve(raw.size() / 16);
  for (size_t i = 0; i < raw.size(); i += 16) {
    m.records.emplace_back(load_le<uint64_t>(raw.data() + i), load_le<uint64_t>(raw.data() + i + 8));
  }
  return m;
}

ChunkIndex parse_chunk_index(std::span<const std::byte> content) {
  Parser p(content);
  ChunkIndex c;
  c.message_start_time = p.u64();
  c.message_end_time = p.u64();
  c.chunk_start_offset = p.u64();
  c.chunk_length = p.u64();
  c.message_index_offsets = p.u16_u64_map("ChunkIndex.message_index_offsets");
  c.message_index_length = p.u64();
  c.compression = p.string("ChunkIndex.compression");
  c.compressed_size = p.u64();
  c.uncompressed_size = p.u64();
  return c;
}

Attachment parse_attachment(std::span<const std::byte> content, size_t* crc_covered) {
  Parser p(content);
  Attachment a;
  a.log_time = p.u64();
  a.create_time = p.u64();
  a.name = p.string("Attachment.name");
  a.media_type = p.string("Attachment.media_type");
  a.data = p.bytes_u64("Attachment.data");
  if (crc_covered) *crc_covered = p.position();
  a.crc = p.u32();
  return a;
}

AttachmentIndex parse_attachment_index(std::span<const std::byte> content) {
  Parser p(content);
  AttachmentIndex a;
  a.offset = p.u64();
  a.length = p.u64();
  a.log_time = p.u64();
  a.create_time = p.u64();
  a.data_size = p.u64();
  a.name = p.string("AttachmentIndex.name");
  a.media_type = p.string("AttachmentIndex.media_type");
  return a;
}

Statistics parse_statistics(std::span<const std::byte> content) {
  Parser p(content);
  Statistics s;
  s.message_count = p.u64();
  s.schema_count = p.u16();
  s.channel_count = p.u32();
  s.attachment_count = p.u32();
  s.metadata_count = p.u32();
  s.chunk_count = p.u32();
  s.message_start_time = p.u64();
  s.message_end_time = p.u64();
  s.channel_message_counts = p.u16_u64_map("Statistics.channel_message_counts");
  return s;
}

Metadata parse_metadata(std::span<const std::byte> content) {
  Parser p(content);
  Metadata m;
  m.name = p.string("Metadata.name");
  m.metadata = p.string_map("Metadata.metadata");
  return m;
}

MetadataIndex parse_metadata_index(std::span<const std::byte> content) {
  Parser p(content);
  MetadataIndex m;
  m.offset = p.u64();
  m.length = p.u64();
  m.name = p.string("MetadataIndex.name");
  return m;
}

SummaryOffset parse_summary_offset(std::span<const std::byte> content) {
  Parser p(content);
  SummaryOffset s;
  s.group_opcode = p.u8();
  s.group_start = p.u64();
  s.group_length = p.u64();
  return s;
}

DataEnd parse_data_end(std::span<const std::byte> content) {
  Parser p(content);
  return DataEnd{p.u32()};
}

Record parse_record(uint8_t opcode, std::span<const std::byte> content) {
  switch (static_cast<Opcode>(opcode)) {
    case Opcode::kHeader:
      return parse_header(content);
    case Opcode::kFooter:
      return parse_footer(content);
    case Opcode::kSchema:
      return parse_schema(content);
    case Opcode::kChannel:
      return parse_channel(content);
    case Opcode::kMessage:
      return parse_message(content);
    case Opcode::kChunk:
      return parse_chunk(content);
    case Opcode::kMessageIndex:
      return parse_message_index(content);
    case Opcode::kChunkIndex:
      return parse_chunk_index(content);
    case Opcode::kAttachment:
      return parse_attachment(content);
    case Opcode::kAttachmentIndex:
      return parse_attachment_index(content);
    case Opcode::kStatistics:
      return parse_statistics(content);
    case Opcode::kMetadata:
      return parse_metadata(content);
    case Opcode::kMetadataIndex:
      return parse_metadata_index(content);
    case Opcode::kSummaryOffset:
      return parse_summary_offset(content);
    case Opcode::kDataEnd:
      return parse_data_end(content);
  }
  return UnknownRecord{opcode, content};
}

void Encoder::string(std::string_view s) {
  u32(static_cast<uint32_t>(s.size()));
  out_.append(s.data(), s.size());
}

void Encoder::bytes_u32(std::span<const std::byte> bytes) {
  u32(static_cast<uint32_t>(bytes.size()));
  out_.append(bytes);
}

void Encoder::bytes_u64(std::span<const std::byte> bytes) {
  u64(bytes.size());
  out_.append(bytes);
}

void Encoder::string_map(const std::map<std::string, std::string>& map) {
  size_t length_at = out_.size();
  u32(0);
  for (const auto& [key, value] : map) {
    string(key);
    string(value);
  }
  store_le<uint32_t>(out_.data() + length_at, static_cast<uint32_t>(out_.size() - length_at - 4));
}

void Encoder::u16_u64_map(const std::map<uint16_t, uint64_t>& map) {
  u32(static_cast<uint32_t>(map.size() * 10));
  for (const auto& [key, value] : map) {
    u16(key);
    u64(value);
  }
}

void append_record(Buffer& out, const Header& r) {
  Encoder e(out);
  e.begin_record(Opcode::kHeader);
  e.string(r.profile);
  e.string(r.library);
  e.end_record();
}

void append_record(Buffer& out, const Footer& r) {
  Encoder e(out);
  e.begin_record(Opcode::kFooter);
  e.u64(r.summary_start);
  e.u64(r.summary_offset_start);
  e.u32(r.summary_crc);
  e.end_record();
}

void append_record(Buffer& out, const Schema& r) {
  Encoder e(out);
  e.begin_record(Opcode::kSchema);
  e.u16(r.id);
  e.string(r.name);
  e.string(r.encoding);
  e.bytes_u32(r.data);
  e.end_record();
}

void append_record(Buffer& out, const Channel& r) {
  Encoder e(out);
  e.begin_record(Opcode::kChannel);
  e.u16(r.id);
  e.u16(r.schema_id);
  e.string(r.topic);
  e.string(r.message_encoding);
  e.string_map(r.metadata);
  e.end_record();
}

void append_record(Buffer& out, const MessageIndex& r) {
  Encoder e(out);
  e.begin_record(Opcode::kMessageIndex);
  e.u16(r.channel_id);
  e.u32(static_cast<uint32_t>(r.records.size() * 16));
  for (const auto& [time, offset] : r.records) {
    e.u64(time);
    e.u64(offset);
  }
  e.end_record();
}

void append_record(Buffer& out, const ChunkIndex& r) {
  Encoder e(out);
  e.begin_record(Opcode::kChunkIndex);
  e.u64(r.message_start_time);
  e.u64(r.message_end_time);
  e.u64(r.chunk_start_offset);
  e.u64(r.chunk_length);
  e.u16_u64_map(r.message_index_offsets);
  e.u64(r.message_index_length);
  e.string(r.compression);
  e.u64(r.compressed_size);
  e.u64(r.uncompressed_size);
  e.end_record();
}

void append_record(Buffer& out, const AttachmentIndex& r) {
  Encoder e(out);
  e.begin_record(Opcode::kAttachmentIndex);
  e.u64(r.offset);
  e.u64(r.length);
  e.u64(r.log_time);
  e.u64(r.create_time);
  e.u64(r.data_size);
  e.string(r.name);
  e.string(r.media_type);
  e.end_record();
}

void append_record(Buffer& out, const Statistics& r) {
  Encoder e(out);
  e.begin_record(Opcode::kStatistics);
  e.u64(r.message_count);
  e.u16(r.schema_count);
  e.u32(r.channel_count);
  e.u32(r.attachment_count);
  e.u32(r.metadata_count);
  e.u32(r.chunk_count);
  e.u64(r.message_start_time);
  e.u64(r.message_end_time);
  e.u16_u64_map(r.channel_message_counts);
  e.end_record();
}

void append_record(Buffer& out, const Metadata& r) {
  Encoder e(out);
  e.begin_record(Opcode::kMetadata);
  e.string(r.name);
  e.string_map(r.metadata);
  e.end_record();
}

void append_record(Buffer& out, const MetadataIndex& r) {
  Encoder e(out);
  e.begin_record(Opcode::kMetadataIndex);
  e.u64(r.offset);
  e.u64(r.length);
  e.string(r.name);
  e.end_record();
}

void append_record(Buffer& out, const SummaryOffset& r) {
  Encoder e(out);
  e.begin_record(Opcode::kSummaryOffset);
  e.u8(r.group_opcode);
  e.u64(r.group_start);
  e.u64(r.group_length);
  e.end_record();
}

void append_record(Buffer& out, const DataEnd& r) {
  Encoder e(out);
  e.begin_record(Opcode::kDataEnd);
  e.u32(r.data_section_crc);
  e.end_record();
}

void append_chunk_prefix(Buffer& out, const Chunk& chunk, uint64_t records_size) {
  Encoder e(out);
  e.u8(static_cast<uint8_t>(Opcode::kChunk));
  e.u64(8 + 8 + 8 + 4 + 4 + chunk.compression.size() + 8 + records_size);
  e.u64(chunk.message_start_time);
  e.u64(chunk.message_end_time);
  e.u64(chunk.uncompressed_size);
  e.u32(chunk.uncompressed_crc);
  e.string(chunk.compression);
  e.u64(records_size);
}

void append_attachment_prefix(Buffer& out, uint64_t log_time, uint64_t create_time, std::string_view name,
                              std::string_view media_type, uint64_t data_size) {
  Encoder e(out);
  e.u8(static_cast<uint8_t>(Opcode::kAttachment));
  e.u64(8 + 8 + 4 + name.size() + 4 + media_type.size() + 8 + data_size + 4);
  e.u64(log_time);
  e.u64(create_time);
  e.string(name);
  e.string(media_type);
  e.u64(data_size);
}

}  // namespace auvkit::log::wire
