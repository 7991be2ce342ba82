#include "log/writer.h"

#include <algorithm>
#include <limits>
#include <optional>

#include "core/error.h"
#include "log/buffer.h"
#include "log/compression.h"
#include "log/crc32.h"
#include "log/wire.h"

namespace auvkit::log {
namespace {
// Small records collect in a buffer so that a stream of unchunked messages does not become a system call
// each; payloads at least this large bypass it.
constexpr size_t kOutBufferBytes = 256 << 10;
constexpr size_t kDirectWriteBytes = 64 << 10;
}  // namespace

struct McapWriter::Impl {
  core::ByteSink& sink;
  WriterOptions options;
  std::optional<ChunkCompressor> compressor;

  Buffer out;             // bytes not yet handed to the sink
  uint64_t position = 0;  // bytes written, including those still in `out`
  bool in_data_section = true;
  uint32_t data_crc = 0;  // CRC of every byte written before DataEnd
  bool closed = false;

  std::vector<Schema> schemas;    // id = index + 1
  std::vector<Channel> channels;  // id = index + 1
  std::vector<uint32_t> next_sequence;
  std::vector<uint64_t> channel_counts;

  // The open chunk: its uncompressed records and, per channel, (log_time, offset) for its MessageIndex.
  Buffer chunk;
  Buffer compressed;
  uint64_t chunk_messages = 0;
  uint64_t chunk_start_time = 0;
  uint64_t chunk_end_time = 0;
  std::vector<std::vector<std::pair<uint64_t, uint64_t>>> chunk_entries;  // by channel id - 1
  std::vector<uint16_t> chunk_channels;                                   // ids with entries

  mutable Statistics stats;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;

  Impl(core::ByteSink& s, WriterOptions o) : sink(s), options(std::move(o)) {}

  void flush_out() {
    if (out.empty()) return;
    sink.write(out.data(), out.size());
    out.clear();
  }

  // Every byte of the file goes through here, so the data-section CRC and the offsets stay exact.
  void emit(std::span<const std::byte> bytes) {
    if (in_data_section) data_crc = crc32_update(data_crc, bytes);
    write_out(bytes);
  }
  // For bytes whose CRC the caller computed already (an uncompressed chunk's records): folding it into
  // the data-section CRC saves a second pass over the chunk.
  void emit_with_crc(std::span<const std::byte> bytes, uint32_t crc) {
    if (in_data_section) data_crc = crc32_combine(data_crc, crc, bytes.size());
    write_out(bytes);
  }
  void write_out(std::span<const std::byte> bytes) {
    position += bytes.size();
    if (bytes.size() >= kDirectWriteBytes) {
      flush_out();
      sink.write(bytes.data(), bytes.size());
      return;
    }
    out.append(bytes);
    if (out.size() >= kOutBufferBytes) flush_out();
  }

  // Appends a record built by `build(Buffer&)` to the open chunk or the data section.
  template <typename Build>
  void emit_record(bool into_chunk, Build&& build) {
    if (into_chunk) {
      build(chunk);
      return;
    }
    Buffer record;
    build(record);
    emit(record.span());
  }

  void flush_chunk() {
    if (chunk.empty()) return;
    Chunk header;
    // Zero times when the chunk holds only schemas and channels, as the specification asks.
    header.message_start_time = chunk_start_time;
    header.message_end_time = chunk_end_time;
    header.uncompressed_size = chunk.size();
    header.uncompressed_crc = crc32(chunk.span());
    header.compression = std::string(compression_name(options.compression));

    std::span<const std::byte> records = chunk.span();
    if (compressor) {
      compressor->compress(chunk.span(), compressed);
      records = compressed.span();
    }

    ChunkIndex index;
    index.message_start_time = header.message_start_time;
    index.message_end_time = header.message_end_time;
    index.chunk_start_offset = position;
    index.compression = header.compression;
    index.compressed_size = records.size();
    index.uncompressed_size = chunk.size();

    Buffer prefix;
    wire::append_chunk_prefix(prefix, header, records.size());
    emit(prefix.span());
    if (compressor) {
      emit(records);
    } else {
      emit_with_crc(records, header.uncompressed_crc);
    }
    index.chunk_length = position - index.chunk_start_offset;

    // One MessageIndex per channel of the chunk, in channel order so output is deterministic.
    std::sort(chunk_channels.begin(), chunk_channels.end());
    uint64_t indexes_start = position;
    Buffer record;
    for (uint16_t id : chunk_channels) {
      auto& entries = chunk_entries[id - 1];
      MessageIndex mi{id, {}};
      mi.records.swap(entries);
      record.clear();
      wire::append_record(record, mi);
      index.message_index_offsets[id] = position;
      emit(record.span());
      mi.records.swap(entries);
      entries.clear();
    }
    index.message_index_length = position - indexes_start;
    chunk_indexes.push_back(std::move(index));
    ++stats.chunk_count;

    chunk_channels.clear();
    chunk.clear();
    chunk_messages = 0;
    chunk_start_time = 0;
    chunk_end_time = 0;
    // One outsized message must not pin its memory for the rest of the run.
    if (chunk.capacity() > 2 * options.chunk_size + (1 << 20)) chunk.release();
    if (compressed.capacity() > 2 * options.chunk_size + (1 << 20)) compressed.release();
  }

  void write_summary_and_footer() {
    Footer footer;
    Buffer summary;
    if (options.summary) {
      footer.summary_start = position;
      std::vector<SummaryOffset> groups;
      // Records of one opcode form one group; the summary offsets point readers at each group.
      auto group = [&](Opcode opcode, auto&& write_all) {
        size_t start = summary.size();
        write_all();
        if (summary.size() > start) {
          groups.push_back(
              {static_cast<uint8_t>(opcode), footer.summary_start + start, summary.size() - start});
        }
      };
      group(Opcode::kSchema, [&] {
        for (const auto& s : schemas) wire::append_record(summary, s);
      });
      group(Opcode::kChannel, [&] {
        for (const auto& c : channels) wire::append_record(summary, c);
      });
      group(Opcode::kStatistics, [&] { wire::append_record(summary, current_statistics()); });
      group(Opcode::kChunkIndex, [&] {
        for (const auto& c : chunk_indexes) wire::append_record(summary, c);
      });
      group(Opcode::kAttachmentIndex, [&] {
        for (const auto& a : attachment_indexes) wire::append_record(summary, a);
      });
      group(Opcode::kMetadataIndex, [&] {
        for (const auto& m : metadata_indexes) wire::append_record(summary, m);
      });
      footer.summary_offset_start = footer.summary_start + summary.size();
      for (const auto& g : groups) wire::append_record(summary, g);
    }
    Buffer tail;
    wire::append_record(tail, footer);
    // The summary CRC covers the summary, the summary offsets and the footer up to its CRC field.
    constexpr size_t kFooterCrcAt = kRecordPrefixBytes + 8 + 8;
    uint32_t crc = crc32_update(crc32(summary.span()), tail.data(), kFooterCrcAt);
    wire::store_le<uint32_t>(tail.data() + kFooterCrcAt, crc);
    tail.append(kMagic.data(), kMagic.size());
    emit(summary.span());
    emit(tail.span());
  }

  const Statistics& current_statistics() const {
    stats.schema_count = static_cast<uint16_t>(schemas.size());
    stats.channel_count = static_cast<uint32_t>(channels.size());
    for (size_t i = 0; i < channel_counts.size(); ++i) {
      if (channel_counts[i] > 0)
        stats.channel_message_counts[static_cast<uint16_t>(i + 1)] = channel_counts[i];
    }
    return stats;
  }

  void require_open(const char* what) const {
    if (closed) throw core::UsageError(std::string("McapWriter: ") + what + " after close()");
  }
};

McapWriter::McapWriter(core::ByteSink& sink, WriterOptions options)
    : impl_(std::make_unique<Impl>(sink, std::move(options))) {
  auto& o = impl_->options;
  if (o.chunk_size == 0) o.chunk_size = 1;
  if (o.use_chunks && o.compression != Compression::kNone)
    impl_->compressor.emplace(o.compression, o.zstd_level);
  Buffer head;
  head.append(kMagic.data(), kMagic.size());
  wire::append_record(head, Header{o.profile, o.library});
  impl_->emit(head.span());
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
    // A destructor must not throw; callers who care about errors call close() themselves.
  }
}

uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding,
                                std::span<const std::byte> data) {
  auto& d = *impl_;
  d.require_open("add_schema");
  for (const auto& s : d.schemas) {
    if (s.name == name && s.encoding == encoding && std::ranges::equal(s.data, data)) return s.id;
  }
  if (d.schemas.size() >= std::numeric_limits<uint16_t>::max()) {
    throw core::UsageError("McapWriter: more than 65535 schemas");
  }
  Schema schema{static_cast<uint16_t>(d.schemas.size() + 1), std::string(name), std::string(encoding),
                std::vector<std::byte>(data.begin(), data.end())};
  d.emit_record(d.options.use_chunks, [&](Buffer& b) { wire::append_record(b, schema); });
  d.schemas.push_back(std::move(schema));
  return d.schemas.back().id;
}

uint16_t McapWriter::add_channel(uint16_t schema_id, std::string_view topic,
                                 std::string_view message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  auto& d = *impl_;
  d.require_open("add_channel");
  if (schema_id > d.schemas.size()) {
    throw core::UsageError("McapWriter: channel '" + std::string(topic) + "' refers to unknown schema id " +
                           std::to_string(schema_id));
  }
  for (const auto& c : d.channels) {
    if (c.schema_id == schema_id && c.topic == topic && c.message_encoding == message_encoding &&
        c.metadata == metadata) {
      return c.id;
    }
  }
  if (d.channels.size() >= std::numeric_limits<uint16_t>::max()) {
    throw core::UsageError("McapWriter: more than 65535 channels");
  }
  Channel channel{static_cast<uint16_t>(d.channels.size() + 1), schema_id, std::string(topic),
                  std::string(message_encoding), metadata};
  d.emit_record(d.options.use_chunks, [&](Buffer& b) { wire::append_record(b, channel); });
  d.channels.push_back(std::move(channel));
  d.next_sequence.push_back(0);
  d.channel_counts.push_back(0);
  d.chunk_entries.emplace_back();
  return d.channels.back().id;
}

void McapWriter::write_message(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns,
                               std::span<const std::byte> data, std::optional<uint32_t> sequence) {
  auto& d = *impl_;
  d.require_open("write_message");
  if (channel_id == 0 || channel_id > d.channels.size()) {
    throw core::UsageError("McapWriter: write_message on unknown channel id " + std::to_string(channel_id));
  }
  const size_t slot = channel_id - 1u;
  uint32_t seq = sequence ? *sequence : d.next_sequence[slot];
  d.next_sequence[slot] = seq + 1;

  auto& st = d.stats;
  if (st.message_count == 0) {
    st.message_start_time = st.message_end_time = log_time_ns;
  } else {
    st.message_start_time = std::min(st.message_start_time, log_time_ns);
    st.message_end_time = std::max(st.message_end_time, log_time_ns);
  }
  ++st.message_count;
  ++d.channel_counts[slot];

  if (!d.options.use_chunks) {
    // Prefix on the stack, data emitted from the caller's buffer: no allocation or copy per message.
    std::byte prefix[kRecordPrefixBytes + wire::kMessageFixedBytes];
    prefix[0] = std::byte{static_cast<uint8_t>(Opcode::kMessage)};
    wire::store_le<uint64_t>(prefix + 1, wire::kMessageFixedBytes + data.size());
    wire::store_le<uint16_t>(prefix + 9, channel_id);
    wire::store_le<uint32_t>(prefix + 11, seq);
    wire::store_le<uint64_t>(prefix + 15, log_time_ns);
    wire::store_le<uint64_t>(prefix + 23, publish_time_ns);
    d.emit(prefix);
    d.emit(data);
    return;
  }
  uint64_t offset = d.chunk.size();
  wire::append_message(d.chunk, channel_id, seq, log_time_ns, publish_time_ns, data);
  if (d.options.message_indexes) {
    auto& entries = d.chunk_entries[slot];
    if (entries.empty()) d.chunk_channels.push_back(channel_id);
    entries.emplace_back(log_time_ns, offset);
  }
  if (d.chunk_messages++ == 0) {
    d.chunk_start_time = d.chunk_end_time = log_time_ns;
  } else {
    d.chunk_start_time = std::min(d.chunk_start_time, log_time_ns);
    d.chunk_end_time = std::max(d.chunk_end_time, log_time_ns);
  }
  if (d.chunk.size() >= d.options.chunk_size) d.flush_chunk();
}

void McapWriter::write_attachment(std::string_view name, std::string_view media_type, uint64_t log_time_ns,
                                  uint64_t create_time_ns, std::span<const std::byte> data) {
  auto& d = *impl_;
  d.require_open("write_attachment");
  d.flush_chunk();
  AttachmentIndex index{
      d.position, 0, log_time_ns, create_time_ns, data.size(), std::string(name), std::string(media_type)};
  Buffer prefix;
  wire::append_attachment_prefix(prefix, log_time_ns, create_time_ns, name, media_type, data.size());
  // The attachment CRC covers its content up to the CRC field: everything after opcode and length.
  uint32_t crc = crc32_update(
      crc32_update(0, prefix.data() + kRecordPrefixBytes, prefix.size() - kRecordPrefixBytes), data);
  d.emit(prefix.span());
  d.emit(data);
  std::byte crc_bytes[4];
  wire::store_le<uint32_t>(crc_bytes, crc);
  d.emit(crc_bytes);
  index.length = d.position - index.offset;
  d.attachment_indexes.push_back(std::move(index));
  ++d.stats.attachment_count;
}

void McapWriter::write_metadata(std::string_view name, const std::map<std::string, std::string>& entries) {
  auto& d = *impl_;
  d.require_open("write_metadata");
  d.flush_chunk();
  MetadataIndex index{d.position, 0, std::string(name)};
  Buffer record;
  wire::append_record(record, Metadata{std::string(name), entries});
  d.emit(record.span());
  index.length = d.position - index.offset;
  d.metadata_indexes.push_back(std::move(index));
  ++d.stats.metadata_count;
}

void McapWriter::close() {
  auto& d = *impl_;
  if (d.closed) return;
  d.closed = true;  // also when a write below throws: the destructor must not try again
  d.flush_chunk();
  Buffer data_end;
  wire::append_record(data_end, DataEnd{d.data_crc});
  d.in_data_section = false;
  d.emit(data_end.span());
  d.write_summary_and_footer();
  d.flush_out();
  d.sink.flush();
}

bool McapWriter::closed() const { return impl_->closed; }
const Statistics& McapWriter::statistics() const { return impl_->current_statistics(); }
uint64_t McapWriter::bytes_written() const { return impl_->position; }
const WriterOptions& McapWriter::options() const { return impl_->options; }

}  // namespace auvkit::log
