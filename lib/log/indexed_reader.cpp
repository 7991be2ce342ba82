#include "log/indexed_reader.h"

#include <algorithm>
#include <cstring>
#include <unordered_set>

#include "core/error.h"
#include "log/buffer.h"
#include "log/compression.h"
#include "log/crc32.h"
#include "log/wire.h"

namespace auvkit::log {
namespace {
constexpr size_t kFooterRecordBytes = kRecordPrefixBytes + 8 + 8 + 4;
constexpr size_t kFooterCrcCovered = kRecordPrefixBytes + 8 + 8;
}  // namespace

struct IndexedReader::Impl {
  core::ByteSource* source = nullptr;
  ReaderOptions options;
  std::string name;
  uint64_t size = 0;

  bool summary_present = false;
  bool has_index = false;
  std::string problem;

  std::optional<Header> header;
  Footer footer;
  std::optional<Statistics> statistics;
  std::map<uint16_t, Schema> schemas;
  std::map<uint16_t, Channel> channels;
  std::vector<ChunkIndex> chunk_indexes;
  std::vector<AttachmentIndex> attachment_indexes;
  std::vector<MetadataIndex> metadata_indexes;
  std::vector<SummaryOffset> summary_offsets;

  ChunkDecompressor decompressor;
  std::vector<Buffer> spare_buffers;  // recycled chunk buffers: no allocation per chunk in steady state
  uint64_t damaged_chunks = 0;
  uint64_t chunks_decompressed = 0;
  size_t max_buffered = 0;
  std::optional<Damage> damage;

  Buffer take_buffer() {
    if (spare_buffers.empty()) return Buffer{};
    Buffer b = std::move(spare_buffers.back());
    spare_buffers.pop_back();
    b.clear();
    return b;
  }
  void give_buffer(Buffer&& b) {
    if (b.capacity() > 0 && spare_buffers.size() < 8) spare_buffers.push_back(std::move(b));
  }

  void note_damage(uint64_t offset, std::string what) {
    ++damaged_chunks;
    if (!damage) damage = Damage{offset, std::move(what)};
  }

  // Reads the whole record at `offset` into `buffer`; `content` gets its content. `expected_length`, if
  // non-zero, is the record length (opcode and length prefix included) an index promised.
  std::string read_record(uint64_t offset, uint64_t expected_length, Opcode expected, Buffer& buffer,
                          std::span<const std::byte>* content) {
    if (offset > size || size - offset < kRecordPrefixBytes)
      return "record offset is past the end of the file";
    std::byte prefix[kRecordPrefixBytes];
    if (source->read_at(offset, prefix, sizeof prefix) != sizeof prefix) return "cannot read the record";
    uint8_t opcode = static_cast<uint8_t>(prefix[0]);
    uint64_t length = wire::load_le<uint64_t>(prefix + 1);
    if (opcode != static_cast<uint8_t>(expected)) {
      return "expected a " + opcode_name(static_cast<uint8_t>(expected)) + " record, found " +
             opcode_name(opcode);
    }
    if (length > options.max_record_bytes || length > size - offset - kRecordPrefixBytes) {
      return opcode_name(opcode) + " record length runs past the end of the file";
    }
    if (expected_length != 0 && expected_length != kRecordPrefixBytes + length) {
      return opcode_name(opcode) + " record length disagrees with its index";
    }
    buffer.resize(static_cast<size_t>(kRecordPrefixBytes + length));
    if (source->read_at(offset, buffer.data(), buffer.size()) != buffer.size())
      return "cannot read the record";
    *content = buffer.span().subspan(kRecordPrefixBytes);
    return {};
  }

  // A chunk's uncompressed records, into `raw` (and `scratch` when compressed).
  std::string load_chunk(const ChunkIndex& index, Buffer& raw, Buffer& scratch,
                         std::span<const std::byte>* records) {
    std::span<const std::byte> content;
    std::string error =
        read_record(index.chunk_start_offset, index.chunk_length, Opcode::kChunk, raw, &content);
    if (!error.empty()) return error;
    Chunk chunk;
    try {
      chunk = wire::parse_chunk(content);
    } catch (const wire::ParseError& e) {
      return std::string("Chunk record malformed: ") + e.what();
    }
    return decode_chunk(chunk, decompressor, scratch, options.validate_crcs, options.max_record_bytes,
                        records);
  }

  void open(core::ByteSource& src) {
    source = &src;
    name = src.name();
    if (!src.seekable()) {
      problem = "input is not seekable (a pipe): read it with StreamReader";
      return;
    }
    size = src.size();
    std::byte magic[kMagic.size()];
    size_t got = src.read_at(0, magic, sizeof magic);
    if (got < sizeof magic || std::memcmp(magic, kMagic.data(), kMagic.size()) != 0) {
      if (got == 0) throw core::InputError(name, 0, "empty input, not an MCAP file");
      if (got < sizeof magic && std::memcmp(magic, kMagic.data(), got) == 0) {
        throw core::InputError(name, 0, "file ends inside the MCAP magic (truncated)");
      }
      throw core::InputError(name, 0, "not an MCAP file (bad magic)");
    }
    Buffer buffer;
    std::span<const std::byte> content;
    if (read_record(kMagic.size(), 0, Opcode::kHeader, buffer, &content).empty()) {
      try {
        header = wire::parse_header(content);
      } catch (const wire::ParseError&) {
        // The header only informs; a bad one does not prevent indexed reading.
      }
    }
    read_summary();
    if (summary_present) {
      has_index = !chunk_indexes.empty() || (statistics && statistics->message_count == 0);
      if (!has_index) {
        problem = statistics ? "the summary has no chunk indexes for the file's " +
                                   std::to_string(statistics->message_count) + " messages"
                             : "the summary has neither chunk indexes nor statistics";
      }
    }
  }

  void read_summary() {
    const uint64_t min_size = kMagic.size() + kRecordPrefixBytes + kFooterRecordBytes + kMagic.size();
    if (size < min_size) {
      problem = "file too short to hold a footer (truncated)";
      return;
    }
    const uint64_t footer_at = size - kMagic.size() - kFooterRecordBytes;
    std::byte tail[kFooterRecordBytes + kMagic.size()];
    if (source->read_at(footer_at, tail, sizeof tail) != sizeof tail) {
      problem = "cannot read the footer";
      return;
    }
    if (std::memcmp(tail + kFooterRecordBytes, kMagic.data(), kMagic.size()) != 0 ||
        tail[0] != std::byte{static_cast<uint8_t>(Opcode::kFooter)} ||
        wire::load_le<uint64_t>(tail + 1) != 20) {
      problem = "no footer and trailing magic at the end of the file (cut short, or still being written)";
      return;
    }
    footer = wire::parse_footer(std::span<const std::byte>(tail + kRecordPrefixBytes, 20));
    if (footer.summary_start == 0) {
      problem = "the file has no summary section";
      return;
    }
    if (footer.summary_start < kMagic.size() || footer.summary_start > footer_at ||
        footer_at - footer.summary_start > options.max_record_bytes) {
      problem = "the footer's summary_start points outside the file";
      return;
    }
    Buffer summary;
    summary.resize(static_cast<size_t>(footer_at - footer.summary_start));
    if (!summary.empty() && source->read_at(footer.summary_start, summary.data(), summary.size()) != summary.size()) {
      problem = "cannot read the summary section";
      return;
    }
    if (options.validate_crcs && footer.summary_crc != 0) {
      uint32_t crc = crc32_update(crc32(summary.span()), tail, kFooterCrcCovered);
      if (crc != footer.summary_crc) {
        problem = "summary CRC mismatch (the summary or footer is corrupt)";
        return;
      }
    }
    auto bytes = summary.span();
    size_t pos = 0;
    try {
      while (pos < bytes.size()) {
        if (bytes.size() - pos < kRecordPrefixBytes)
          throw wire::ParseError("summary ends inside a record prefix");
        uint8_t opcode = static_cast<uint8_t>(bytes[pos]);
        uint64_t length = wire::load_le<uint64_t>(bytes.data() + pos + 1);
        if (length > bytes.size() - pos - kRecordPrefixBytes)
          throw wire::ParseError("summary record runs past the footer");
        auto content = bytes.subspan(pos + kRecordPrefixBytes, static_cast<size_t>(length));
        switch (static_cast<Opcode>(opcode)) {
          case Opcode::kSchema: {
            Schema s = wire::parse_schema(content);
            if (s.id != 0) schemas.insert_or_assign(s.id, std::move(s));
            break;
          }
          case Opcode::kChannel: {
            Channel c = wire::parse_channel(content);
            channels.insert_or_assign(c.id, std::move(c));
            break;
          }
          case Opcode::kChunkIndex:
            chunk_indexes.push_back(wire::parse_chunk_index(content));
            break;
          case Opcode::kAttachmentIndex:
            attachment_indexes.push_back(wire::parse_attachment_index(content));
            break;
          case Opcode::kMetadataIndex:
            metadata_indexes.push_back(wire::parse_metadata_index(content));
            break;
          case Opcode::kStatistics:
            statistics = wire::parse_statistics(content);
            break;
          case Opcode::kSummaryOffset:
            summary_offsets.push_back(wire::parse_summary_offset(content));
            break;
          default:
            break;  // other records have no business here; ignoring them is harmless
        }
        pos += kRecordPrefixBytes + static_cast<size_t>(length);
      }
    } catch (const wire::ParseError& e) {
      problem = "summary record at byte " + std::to_string(footer.summary_start + pos) +
                " is malformed: " + e.what();
      chunk_indexes.clear();
      return;
    }
    summary_present = true;
  }
};

// One query: the chunks that may match, the chunks open now (a min-heap on their next message) and
// a per-channel verdict on the topic filter.
struct MessageCursor::Impl {
  struct Entry {
    uint64_t log_time;
    size_t pos;  // offset of the Message record within the chunk's records
  };
  struct OpenChunk {
    Buffer raw;
    Buffer scratch;
    std::span<const std::byte> records;
    uint64_t offset = 0;
    std::vector<Entry> entries;
    size_t next = 0;
  };

  IndexedReader::Impl& reader;
  ReadFilter filter;
  std::unordered_set<std::string> topics;
  std::vector<int8_t> verdict;  // by channel id: -1 not decided, 0 excluded, 1 wanted
  std::vector<const ChunkIndex*> pending;
  size_t next_pending = 0;
  std::vector<std::unique_ptr<OpenChunk>> heap;
  std::unique_ptr<OpenChunk> retired;  // exhausted, but the last view still points into it
  std::vector<std::unique_ptr<OpenChunk>> spare_chunks;

  Impl(IndexedReader::Impl& r, const ReadFilter& f)
      : reader(r), filter(f), topics(f.topics.begin(), f.topics.end()) {
    verdict.assign(65536, -1);
    if (!reader.has_index || (filter.start_ns >= filter.end_ns && !filter.unbounded_end())) return;
    for (const auto& index : reader.chunk_indexes) {
      if (!filter.overlaps(index.message_start_time, index.message_end_time)) continue;
      if (!topics.empty() && !index.message_index_offsets.empty()) {
        // An empty map means "no message index", so only a non-empty one can rule the chunk out. A
        // channel the summary does not describe may still be wanted: keep the chunk and look inside.
        bool maybe = false;
        for (const auto& entry : index.message_index_offsets) {
          if (wanted(entry.first) != 0) {
            maybe = true;
            break;
          }
        }
        if (!maybe) continue;
      }
      pending.push_back(&index);
    }
    std::sort(pending.begin(), pending.end(), [](const ChunkIndex* a, const ChunkIndex* b) {
      if (a->message_start_time != b->message_start_time)
        return a->message_start_time < b->message_start_time;
      return a->chunk_start_offset < b->chunk_start_offset;
    });
  }

  // 1 wanted, 0 not, -1 unknown channel (not described yet).
  int wanted(uint16_t channel_id) {
    int8_t& v = verdict[channel_id];
    if (v >= 0) return v;
    if (topics.empty()) return v = 1;
    auto it = reader.channels.find(channel_id);
    if (it == reader.channels.end()) return -1;
    return v = topics.count(it->second.topic) ? 1 : 0;
  }

  // Heap order: earliest log time first, ties in file order. A chunk is in the heap once (by its next
  // entry) and its entries are sorted by (time, position), so the chunk offset settles ties.
  static bool later(const std::unique_ptr<OpenChunk>& a, const std::unique_ptr<OpenChunk>& b) {
    const Entry& x = a->entries[a->next];
    const Entry& y = b->entries[b->next];
    if (x.log_time != y.log_time) return x.log_time > y.log_time;
    return a->offset > b->offset;
  }

  void recycle(std::unique_ptr<OpenChunk> chunk) {
    if (!chunk) return;
    chunk->entries.clear();
    chunk->next = 0;
    chunk->records = {};
    if (spare_chunks.size() < 4) spare_chunks.push_back(std::move(chunk));
  }

  void note_memory() {
    size_t total = 0;
    auto add = [&](const std::unique_ptr<OpenChunk>& c) {
      if (c) total += c->raw.capacity() + c->scratch.capacity() + c->entries.capacity() * sizeof(Entry);
    };
    for (const auto& c : heap) add(c);
    for (const auto& c : spare_chunks) add(c);
    add(retired);
    reader.max_buffered = std::max(reader.max_buffered, total);
  }

  void load(const ChunkIndex& index) {
    std::unique_ptr<OpenChunk> chunk;
    if (!spare_chunks.empty()) {
      chunk = std::move(spare_chunks.back());
      spare_chunks.pop_back();
    } else {
      chunk = std::make_unique<OpenChunk>();
    }
    chunk->offset = index.chunk_start_offset;
    ++reader.chunks_decompressed;
    std::string error = reader.load_chunk(index, chunk->raw, chunk->scratch, &chunk->records);
    if (error.empty()) error = scan(*chunk);
    if (!error.empty()) {
      reader.note_damage(index.chunk_start_offset, "chunk: " + error);
      recycle(std::move(chunk));
      return;
    }
    if (chunk->entries.empty()) {
      recycle(std::move(chunk));
      return;
    }
    // Within a chunk messages may be out of order; sort by (time, position) like the merge across chunks.
    std::sort(chunk->entries.begin(), chunk->entries.end(), [](const Entry& a, const Entry& b) {
      return a.log_time != b.log_time ? a.log_time < b.log_time : a.pos < b.pos;
    });
    heap.push_back(std::move(chunk));
    std::push_heap(heap.begin(), heap.end(), later);
    note_memory();
  }

  // Walks the chunk's records: picks up schemas and channels the summary lacked and collects the
  // messages that pass the filter.
  std::string scan(OpenChunk& chunk) {
    auto records = chunk.records;
    size_t pos = 0;
    while (pos < records.size()) {
      if (records.size() - pos < kRecordPrefixBytes) return "chunk records end inside a record prefix";
      uint8_t opcode = static_cast<uint8_t>(records[pos]);
      uint64_t length = wire::load_le<uint64_t>(records.data() + pos + 1);
      if (length > records.size() - pos - kRecordPrefixBytes)
        return "record inside the chunk runs past its end";
      auto content = records.subspan(pos + kRecordPrefixBytes, static_cast<size_t>(length));
      try {
        switch (static_cast<Opcode>(opcode)) {
          case Opcode::kMessage: {
            if (content.size() < wire::kMessageFixedBytes) return "Message record too short";
            uint16_t channel = wire::load_le<uint16_t>(content.data());
            uint64_t log_time = wire::load_le<uint64_t>(content.data() + 6);
            if (filter.contains(log_time) && wanted(channel) == 1) {
              chunk.entries.push_back({log_time, pos});
            }
            break;
          }
          case Opcode::kSchema: {
            Schema s = wire::parse_schema(content);
            if (s.id != 0 && !reader.schemas.count(s.id)) reader.schemas.emplace(s.id, std::move(s));
            break;
          }
          case Opcode::kChannel: {
            Channel c = wire::parse_channel(content);
            if (!reader.channels.count(c.id)) {
              verdict[c.id] = -1;
              reader.channels.emplace(c.id, std::move(c));
            }
            break;
          }
          default:
            break;
        }
      } catch (const wire::ParseError& e) {
        return e.what();
      }
      pos += kRecordPrefixBytes + static_cast<size_t>(length);
    }
    return {};
  }

  bool next(MessageView& view) {
    recycle(std::move(retired));
    for (;;) {
      // Open every chunk that could hold a message no later than the earliest one open now.
      while (next_pending < pending.size()) {
        const ChunkIndex* index = pending[next_pending];
        if (!heap.empty()) {
          const auto& top = heap.front();
          if (index->message_start_time > top->entries[top->next].log_time) break;
        }
        ++next_pending;
        load(*index);
      }
      if (heap.empty()) {
        if (next_pending >= pending.size()) return false;
        continue;
      }
      std::pop_heap(heap.begin(), heap.end(), later);
      std::unique_ptr<OpenChunk> chunk = std::move(heap.back());
      heap.pop_back();
      const Entry entry = chunk->entries[chunk->next++];
      auto content = chunk->records.subspan(entry.pos + kRecordPrefixBytes,
                                            wire::load_le<uint64_t>(chunk->records.data() + entry.pos + 1));
      Message m = wire::parse_message(content);
      auto ch = reader.channels.find(m.channel_id);
      view.channel = &ch->second;  // wanted() == 1 implies the channel is known
      auto sc = reader.schemas.find(view.channel->schema_id);
      view.schema = sc == reader.schemas.end() ? nullptr : &sc->second;
      view.sequence = m.sequence;
      view.log_time = m.log_time;
      view.publish_time = m.publish_time;
      view.data = m.data;
      view.offset = chunk->offset;
      if (chunk->next < chunk->entries.size()) {
        heap.push_back(std::move(chunk));
        std::push_heap(heap.begin(), heap.end(), later);
      } else {
        retired = std::move(chunk);
      }
      return true;
    }
  }
};

MessageCursor::MessageCursor(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
MessageCursor::~MessageCursor() = default;
bool MessageCursor::next(MessageView& message) { return impl_->next(message); }

IndexedReader::IndexedReader() : impl_(std::make_unique<Impl>()) {}
IndexedReader::~IndexedReader() = default;

std::unique_ptr<IndexedReader> IndexedReader::open(core::ByteSource& source, ReaderOptions options) {
  std::unique_ptr<IndexedReader> reader(new IndexedReader());
  reader->impl_->options = options;
  reader->impl_->open(source);
  return reader;
}

bool IndexedReader::summary_present() const { return impl_->summary_present; }
bool IndexedReader::has_index() const { return impl_->has_index; }
const std::string& IndexedReader::index_problem() const { return impl_->problem; }
const std::optional<Header>& IndexedReader::header() const { return impl_->header; }
const Footer& IndexedReader::footer() const { return impl_->footer; }
const std::optional<Statistics>& IndexedReader::statistics() const { return impl_->statistics; }
const std::map<uint16_t, Schema>& IndexedReader::schemas() const { return impl_->schemas; }
const std::map<uint16_t, Channel>& IndexedReader::channels() const { return impl_->channels; }
const std::vector<ChunkIndex>& IndexedReader::chunk_indexes() const { return impl_->chunk_indexes; }
const std::vector<AttachmentIndex>& IndexedReader::attachment_indexes() const {
  return impl_->attachment_indexes;
}
const std::vector<MetadataIndex>& IndexedReader::metadata_indexes() const { return impl_->metadata_indexes; }
const std::vector<SummaryOffset>& IndexedReader::summary_offsets() const { return impl_->summary_offsets; }
uint64_t IndexedReader::chunks_decompressed() const { return impl_->chunks_decompressed; }
size_t IndexedReader::max_buffered_bytes() const { return impl_->max_buffered; }
uint64_t IndexedReader::damaged_chunks() const { return impl_->damaged_chunks; }
const std::optional<Damage>& IndexedReader::damage() const { return impl_->damage; }

std::unique_ptr<MessageCursor> IndexedReader::messages(const ReadFilter& filter) {
  return std::unique_ptr<MessageCursor>(
      new MessageCursor(std::make_unique<MessageCursor::Impl>(*impl_, filter)));
}

std::vector<std::byte> IndexedReader::read_chunk_records(const ChunkIndex& index) {
  Buffer raw;
  Buffer scratch;
  std::span<const std::byte> records;
  std::string error = impl_->load_chunk(index, raw, scratch, &records);
  if (!error.empty()) throw core::InputError(impl_->name, index.chunk_start_offset, "chunk: " + error);
  return {records.begin(), records.end()};
}

std::vector<MessageIndex> IndexedReader::read_message_indexes(const ChunkIndex& index) {
  std::vector<MessageIndex> result;
  auto& d = *impl_;
  const uint64_t start = index.chunk_start_offset + index.chunk_length;
  if (index.message_index_length == 0) return result;
  if (start > d.size || index.message_index_length > d.size - start ||
      index.message_index_length > d.options.max_record_bytes) {
    throw core::InputError(d.name, start, "message indexes run past the end of the file");
  }
  Buffer bytes;
  bytes.resize(static_cast<size_t>(index.message_index_length));
  if (d.source->read_at(start, bytes.data(), bytes.size()) != bytes.size()) {
    throw core::InputError(d.name, start, "cannot read the message indexes");
  }
  size_t pos = 0;
  try {
    while (pos < bytes.size()) {
      if (bytes.size() - pos < kRecordPrefixBytes) throw wire::ParseError("ends inside a record prefix");
      uint8_t opcode = static_cast<uint8_t>(bytes.data()[pos]);
      uint64_t length = wire::load_le<uint64_t>(bytes.data() + pos + 1);
      if (length > bytes.size() - pos - kRecordPrefixBytes)
        throw wire::ParseError("record runs past the indexes");
      if (opcode == static_cast<uint8_t>(Opcode::kMessageIndex)) {
        result.push_back(wire::parse_message_index(bytes.span().subspan(pos + kRecordPrefixBytes, length)));
      }
      pos += kRecordPrefixBytes + static_cast<size_t>(length);
    }
  } catch (const wire::ParseError& e) {
    throw core::InputError(d.name, start + pos, std::string("message index malformed: ") + e.what());
  }
  return result;
}

IndexedReader::OwnedAttachment IndexedReader::read_attachment(const AttachmentIndex& index) {
  auto& d = *impl_;
  Buffer buffer;
  std::span<const std::byte> content;
  std::string error = d.read_record(index.offset, index.length, Opcode::kAttachment, buffer, &content);
  if (!error.empty()) throw core::InputError(d.name, index.offset, error);
  try {
    size_t covered = 0;
    Attachment a = wire::parse_attachment(content, &covered);
    if (d.options.validate_crcs && a.crc != 0 && crc32(content.first(covered)) != a.crc) {
      throw core::InputError(d.name, index.offset, "attachment '" + a.name + "': CRC mismatch");
    }
    return {a.log_time, a.create_time, a.name, a.media_type, {a.data.begin(), a.data.end()}};
  } catch (const wire::ParseError& e) {
    throw core::InputError(d.name, index.offset, std::string("attachment malformed: ") + e.what());
  }
}

Metadata IndexedReader::read_metadata(const MetadataIndex& index) {
  auto& d = *impl_;
  Buffer buffer;
  std::span<const std::byte> content;
  std::string error = d.read_record(index.offset, index.length, Opcode::kMetadata, buffer, &content);
  if (!error.empty()) throw core::InputError(d.name, index.offset, error);
  try {
    return wire::parse_metadata(content);
  } catch (const wire::ParseError& e) {
    throw core::InputError(d.name, index.offset, std::string("metadata malformed: ") + e.what());
  }
}

}  // namespace auvkit::log
