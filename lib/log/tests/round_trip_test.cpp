// Writer -> readers round trips in every compression mode, chunked and unchunked, read from memory and
// from a pipe: records equal, CRCs valid, indexes pointing at the right records.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "core/error.h"
#include "log/mcap.h"
#include "log/tests/test_util.h"
#include "log/wire.h"

namespace auvkit::log {
namespace {

using testing::CapturedMessage;
using testing::Mission;
using testing::MissionSpec;

struct Mode {
  Compression compression;
  bool chunks;
};

std::string mode_name(const ::testing::TestParamInfo<Mode>& info) {
  std::string c = info.param.compression == Compression::kNone
                      ? "none"
                      : std::string(compression_name(info.param.compression));
  return c + (info.param.chunks ? "_chunked" : "_unchunked");
}

class RoundTrip : public ::testing::TestWithParam<Mode> {
 protected:
  static WriterOptions options() {
    WriterOptions o;
    o.compression = GetParam().compression;
    o.use_chunks = GetParam().chunks;
    o.chunk_size = 16 << 10;  // several chunks from a small mission
    return o;
  }
  static const Mission& mission() {
    static std::map<std::pair<int, bool>, Mission> cache;
    auto key = std::make_pair(static_cast<int>(GetParam().compression), GetParam().chunks);
    auto it = cache.find(key);
    if (it == cache.end()) {
      MissionSpec spec;
      spec.pings = 60;
      spec.samples_per_ping = 512;
      it = cache.emplace(key, testing::write_mission(spec, options())).first;
    }
    return it->second;
  }
};

TEST_P(RoundTrip, EveryRecordReadsBackEqualFromMemoryAndFromAPipe) {
  const Mission& m = mission();
  for (bool seekable : {true, false}) {
    auto result = testing::read_stream(m.file, seekable);
    ASSERT_FALSE(result.damage) << to_string(*result.damage);
    EXPECT_TRUE(result.complete);
    EXPECT_EQ(result.messages, m.messages) << "seekable=" << seekable;
  }
  core::MemorySource pipe(m.file, "pipe", false);
  StreamReader reader(pipe);
  std::vector<Schema> schemas;
  std::vector<Channel> channels;
  std::vector<std::string> attachments;
  bool after_data_end = false;
  while (auto record = reader.next_record()) {
    if (std::holds_alternative<DataEnd>(*record)) after_data_end = true;
    if (after_data_end) continue;
    if (auto* s = std::get_if<Schema>(&*record)) schemas.push_back(*s);
    if (auto* c = std::get_if<Channel>(&*record)) channels.push_back(*c);
    if (auto* a = std::get_if<Attachment>(&*record)) {
      attachments.push_back(a->name + "|" + a->media_type + "|" + std::to_string(a->log_time) + "|" +
                            std::to_string(a->create_time) + "|" +
                            std::string(reinterpret_cast<const char*>(a->data.data()), a->data.size()));
    }
  }
  ASSERT_FALSE(reader.damage());
  ASSERT_TRUE(reader.header());
  EXPECT_EQ(reader.header()->profile, "protobuf");
  EXPECT_EQ(reader.header()->library, "auvkit");
  ASSERT_EQ(schemas.size(), 2u);
  EXPECT_EQ(schemas[0].name, "auvkit.SidescanPing");
  EXPECT_EQ(schemas[0].encoding, "protobuf");
  EXPECT_EQ(schemas[0].data, testing::to_bytes("ping descriptor set"));
  ASSERT_EQ(channels.size(), 4u);
  EXPECT_EQ(channels[0].topic, "/sonar/sss/port");
  EXPECT_EQ(channels[0].metadata, (std::map<std::string, std::string>{{"side", "port"}}));
  EXPECT_EQ(channels[0].schema_id, schemas[0].id);
  EXPECT_EQ(channels[3].schema_id, 0);
  EXPECT_EQ(attachments, std::vector<std::string>{
                             "calibration.yaml|text/yaml|1700000003000000000|1700000002999999995|gain: 3\n"});
  ASSERT_EQ(reader.metadata().size(), 1u);
  EXPECT_EQ(reader.metadata()[0].name, "mission");
  EXPECT_EQ(reader.metadata()[0].metadata.at("vehicle"), "test-auv");
  ASSERT_TRUE(reader.statistics());
  EXPECT_EQ(*reader.statistics(), m.statistics);
  EXPECT_EQ(m.statistics.message_count, m.messages.size());
  EXPECT_EQ(m.statistics.channel_count, 4u);
  EXPECT_EQ(m.statistics.schema_count, 2u);
  EXPECT_EQ(m.statistics.attachment_count, 1u);
  EXPECT_EQ(m.statistics.metadata_count, 1u);
  EXPECT_EQ(m.statistics.channel_message_counts.at(1), 60u);
  if (GetParam().chunks) {
    EXPECT_GT(m.statistics.chunk_count, 3u);
  } else {
    EXPECT_EQ(m.statistics.chunk_count, 0u);
  }
}

TEST_P(RoundTrip, DataSectionSummaryChunkAndAttachmentCrcsAreValid) {
  const auto& file = mission().file;
  ASSERT_GE(file.size(), 16u);
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), file.begin()));
  EXPECT_TRUE(std::equal(kMagic.begin(), kMagic.end(), file.end() - 8));
  auto records = testing::walk_top_level(file);
  ASSERT_FALSE(records.empty());
  ASSERT_EQ(records.back().opcode, static_cast<uint8_t>(Opcode::kFooter));
  ASSERT_EQ(records.back().offset + records.back().length + 8, file.size());
  std::span<const std::byte> bytes(file);
  int chunks = 0;
  for (const auto& r : records) {
    auto content = bytes.subspan(r.offset + 9, r.length - 9);
    if (r.opcode == static_cast<uint8_t>(Opcode::kDataEnd)) {
      EXPECT_EQ(wire::parse_data_end(content).data_section_crc, crc32(bytes.first(r.offset)));
    } else if (r.opcode == static_cast<uint8_t>(Opcode::kFooter)) {
      Footer f = wire::parse_footer(content);
      ASSERT_NE(f.summary_start, 0u);
      EXPECT_EQ(f.summary_crc, crc32(bytes.subspan(f.summary_start, r.offset + 25 - f.summary_start)));
    } else if (r.opcode == static_cast<uint8_t>(Opcode::kChunk)) {
      ++chunks;
      Chunk c = wire::parse_chunk(content);
      EXPECT_EQ(c.compression, compression_name(GetParam().compression));
      ASSERT_NE(c.uncompressed_crc, 0u);
      core::MemorySource source(file);
      auto reader = IndexedReader::open(source);
      ChunkIndex index;
      index.chunk_start_offset = r.offset;
      index.chunk_length = r.length;
      auto uncompressed = reader->read_chunk_records(index);
      EXPECT_EQ(uncompressed.size(), c.uncompressed_size);
      EXPECT_EQ(crc32(uncompressed), c.uncompressed_crc);
    } else if (r.opcode == static_cast<uint8_t>(Opcode::kAttachment)) {
      size_t covered = 0;
      Attachment a = wire::parse_attachment(content, &covered);
      EXPECT_EQ(a.crc, crc32(content.first(covered)));
    }
  }
  EXPECT_EQ(chunks, static_cast<int>(mission().statistics.chunk_count));
}

TEST_P(RoundTrip, IndexesPointAtTheRecordsTheyDescribe) {
  const auto& file = mission().file;
  core::MemorySource source(file);
  auto reader = IndexedReader::open(source);
  ASSERT_TRUE(reader->summary_present()) << reader->index_problem();
  if (!GetParam().chunks) {
    EXPECT_FALSE(reader->has_index());
    EXPECT_FALSE(reader->index_problem().empty());
    return;
  }
  ASSERT_TRUE(reader->has_index()) << reader->index_problem();
  std::map<uint64_t, testing::TopRecord> by_offset;
  for (const auto& r : testing::walk_top_level(file)) by_offset[r.offset] = r;

  uint64_t indexed_messages = 0;
  for (const ChunkIndex& ci : reader->chunk_indexes()) {
    ASSERT_TRUE(by_offset.count(ci.chunk_start_offset));
    EXPECT_EQ(by_offset[ci.chunk_start_offset].opcode, static_cast<uint8_t>(Opcode::kChunk));
    EXPECT_EQ(by_offset[ci.chunk_start_offset].length, ci.chunk_length);
    auto records = reader->read_chunk_records(ci);
    EXPECT_EQ(records.size(), ci.uncompressed_size);
    std::span<const std::byte> rec(records);
    // Count the chunk's messages independently of the index.
    uint64_t messages_in_chunk = 0;
    for (size_t pos = 0; pos < rec.size();) {
      uint64_t len = wire::load_le<uint64_t>(rec.data() + pos + 1);
      if (rec[pos] == std::byte{5}) ++messages_in_chunk;
      pos += 9 + len;
    }
    auto indexes = reader->read_message_indexes(ci);
    ASSERT_EQ(indexes.size(), ci.message_index_offsets.size());
    uint64_t entries = 0, min_t = UINT64_MAX, max_t = 0;
    for (const MessageIndex& mi : indexes) {
      ASSERT_TRUE(ci.message_index_offsets.count(mi.channel_id));
      uint64_t at = ci.message_index_offsets.at(mi.channel_id);
      ASSERT_TRUE(by_offset.count(at));
      EXPECT_EQ(by_offset[at].opcode, static_cast<uint8_t>(Opcode::kMessageIndex));
      for (const auto& [t, off] : mi.records) {
        ASSERT_LT(off + 9, rec.size());
        ASSERT_EQ(rec[off], std::byte{5});
        Message m = wire::parse_message(rec.subspan(off + 9, wire::load_le<uint64_t>(rec.data() + off + 1)));
        EXPECT_EQ(m.channel_id, mi.channel_id);
        EXPECT_EQ(m.log_time, t);
        min_t = std::min(min_t, t);
        max_t = std::max(max_t, t);
        ++entries;
      }
    }
    EXPECT_EQ(entries, messages_in_chunk);
    EXPECT_EQ(ci.message_start_time, min_t);
    EXPECT_EQ(ci.message_end_time, max_t);
    EXPECT_EQ(ci.compression, compression_name(GetParam().compression));
    indexed_messages += entries;
  }
  EXPECT_EQ(indexed_messages, mission().messages.size());

  ASSERT_EQ(reader->attachment_indexes().size(), 1u);
  auto attachment = reader->read_attachment(reader->attachment_indexes()[0]);
  EXPECT_EQ(attachment.name, "calibration.yaml");
  EXPECT_EQ(attachment.data, testing::to_bytes("gain: 3\n"));
  ASSERT_EQ(reader->metadata_indexes().size(), 1u);
  EXPECT_EQ(reader->read_metadata(reader->metadata_indexes()[0]).metadata.at("origin_lat"), "43.1");

  // Summary offsets: one per group, each group exactly the summary records of its opcode.
  std::set<uint8_t> seen;
  for (const SummaryOffset& so : reader->summary_offsets()) {
    EXPECT_TRUE(seen.insert(so.group_opcode).second);
    uint64_t pos = so.group_start;
    while (pos < so.group_start + so.group_length) {
      ASSERT_TRUE(by_offset.count(pos));
      EXPECT_EQ(by_offset[pos].opcode, so.group_opcode);
      pos += by_offset[pos].length;
    }
    EXPECT_EQ(pos, so.group_start + so.group_length);
  }
  EXPECT_EQ(seen, (std::set<uint8_t>{3, 4, 8, 10, 11, 13}));
}

TEST_P(RoundTrip, TimeWindowAndTopicQueriesMatchBruteForce) {
  const Mission& m = mission();
  core::MemorySource source(m.file);
  auto reader = IndexedReader::open(source);
  if (!GetParam().chunks) {
    EXPECT_FALSE(reader->has_index());
    return;
  }
  const std::vector<std::string> topics = {"/sonar/sss/port", "/sonar/sss/starboard", "/nav/pose",
                                           "/nav/depth"};
  const uint64_t t_begin = m.statistics.message_start_time, t_end = m.statistics.message_end_time;
  std::mt19937_64 rng(42);
  for (int q = 0; q < 60; ++q) {
    ReadFilter filter;
    for (const auto& t : topics) {
      if (q % 3 != 0 && rng() % 2) filter.topics.push_back(t);
    }
    if (q % 4 != 0) {
      uint64_t a = t_begin - 1000 + rng() % (t_end - t_begin + 2000);
      uint64_t b = t_begin - 1000 + rng() % (t_end - t_begin + 2000);
      filter.start_ns = std::min(a, b);
      filter.end_ns = std::max(a, b) + (q % 5 == 0 ? 0 : 1);
    }
    std::vector<CapturedMessage> expected;
    for (const auto& msg : m.messages) {
      bool topic_ok = filter.topics.empty() ||
                      std::find(filter.topics.begin(), filter.topics.end(), msg.topic) != filter.topics.end();
      if (topic_ok && msg.log_time >= filter.start_ns && msg.log_time < filter.end_ns)
        expected.push_back(msg);
    }
    std::stable_sort(expected.begin(), expected.end(),
                     [](const auto& x, const auto& y) { return x.log_time < y.log_time; });

    uint64_t before = reader->chunks_decompressed();
    std::vector<CapturedMessage> got;
    reader->read_messages(filter, [&](const MessageView& v) {
      got.push_back(testing::capture(v));
      return true;
    });
    EXPECT_EQ(got, expected) << "query " << q;
    // Only chunks overlapping the window and holding a wanted channel are decompressed.
    uint64_t needed = 0;
    for (const auto& ci : reader->chunk_indexes()) {
      if (ci.message_end_time < filter.start_ns || ci.message_start_time >= filter.end_ns) continue;
      bool has_topic = filter.topics.empty();
      for (const auto& [id, off] : ci.message_index_offsets) {
        const auto& topic = reader->channels().at(id).topic;
        if (std::find(filter.topics.begin(), filter.topics.end(), topic) != filter.topics.end())
          has_topic = true;
      }
      needed += has_topic;
    }
    EXPECT_EQ(reader->chunks_decompressed() - before, needed) << "query " << q;
  }
}

INSTANTIATE_TEST_SUITE_P(Modes, RoundTrip,
                         ::testing::Values(Mode{Compression::kNone, true}, Mode{Compression::kLz4, true},
                                           Mode{Compression::kZstd, true}, Mode{Compression::kNone, false},
                                           Mode{Compression::kZstd, false}),
                         mode_name);

std::vector<std::byte> write_with(const WriterOptions& options,
                                  const std::function<void(McapWriter&)>& body) {
  core::MemorySink sink;
  McapWriter writer(sink, options);
  body(writer);
  writer.close();
  return sink.take();
}

TEST(McapWriter, DeduplicatesIdenticalSchemasAndChannels) {
  auto file = write_with({}, [](McapWriter& w) {
    auto a = w.add_schema("A", "protobuf", testing::to_bytes("x"));
    EXPECT_EQ(w.add_schema("A", "protobuf", testing::to_bytes("x")), a);
    auto b = w.add_schema("A", "protobuf", testing::to_bytes("y"));
    EXPECT_NE(b, a);
    auto c1 = w.add_channel(a, "/t", "protobuf", {{"k", "v"}});
    EXPECT_EQ(w.add_channel(a, "/t", "protobuf", {{"k", "v"}}), c1);
    EXPECT_NE(w.add_channel(a, "/t", "protobuf", {{"k", "w"}}), c1);
    EXPECT_NE(w.add_channel(b, "/t", "protobuf", {{"k", "v"}}), c1);
  });
  core::MemorySource source(file);
  auto reader = IndexedReader::open(source);
  EXPECT_EQ(reader->schemas().size(), 2u);
  EXPECT_EQ(reader->channels().size(), 3u);
}

TEST(McapWriter, SequenceCountsPerChannelUnlessGiven) {
  auto file = write_with({}, [](McapWriter& w) {
    auto a = w.add_channel(0, "/a", "json");
    auto b = w.add_channel(0, "/b", "json");
    std::vector<std::byte> d(3);
    w.write_message(a, 10, 10, d);
    w.write_message(b, 11, 11, d);
    w.write_message(a, 12, 12, d);
    w.write_message(a, 13, 13, d, 100);
    w.write_message(a, 14, 14, d);
  });
  auto r = testing::read_stream(file);
  std::vector<uint32_t> seq;
  for (const auto& m : r.messages) seq.push_back(m.sequence);
  EXPECT_EQ(seq, (std::vector<uint32_t>{0, 0, 1, 100, 101}));
}

TEST(McapWriter, RejectsUnknownIdsAndUseAfterClose) {
  core::MemorySink sink;
  McapWriter w(sink);
  EXPECT_THROW(w.add_channel(7, "/x", "protobuf"), core::UsageError);
  std::vector<std::byte> d(1);
  EXPECT_THROW(w.write_message(1, 0, 0, d), core::UsageError);
  w.close();
  EXPECT_THROW(w.add_schema("s", "e", d), core::UsageError);
  EXPECT_NO_THROW(w.close());
}

TEST(McapWriter, DestructorClosesTheFile) {
  core::MemorySink sink;
  {
    McapWriter w(sink);
    auto c = w.add_channel(0, "/a", "json");
    w.write_message(c, 5, 5, testing::to_bytes("{}"));
  }
  auto r = testing::read_stream(sink.bytes());
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.messages.size(), 1u);
}

TEST(McapWriter, EmptyFileIsCompleteAndIndexed) {
  auto file = write_with({}, [](McapWriter&) {});
  auto r = testing::read_stream(file);
  EXPECT_TRUE(r.complete);
  EXPECT_TRUE(r.messages.empty());
  core::MemorySource source(file);
  auto reader = IndexedReader::open(source);
  EXPECT_TRUE(reader->has_index()) << reader->index_problem();
  ASSERT_TRUE(reader->statistics());
  EXPECT_EQ(reader->statistics()->message_count, 0u);
}

TEST(McapWriter, WithoutSummaryTheStreamStillReadsAndTheIndexSaysWhy) {
  WriterOptions o;
  o.summary = false;
  auto file = write_with(o, [](McapWriter& w) {
    auto c = w.add_channel(0, "/a", "json");
    w.write_message(c, 5, 5, testing::to_bytes("{}"));
  });
  auto r = testing::read_stream(file);
  EXPECT_TRUE(r.complete);
  EXPECT_EQ(r.messages.size(), 1u);
  core::MemorySource source(file);
  auto reader = IndexedReader::open(source);
  EXPECT_FALSE(reader->summary_present());
  EXPECT_FALSE(reader->has_index());
  EXPECT_NE(reader->index_problem().find("no summary"), std::string::npos);
}

TEST(McapWriter, WithoutMessageIndexesChunkIndexesHaveEmptyMapsAndStillServeQueries) {
  WriterOptions o;
  o.message_indexes = false;
  o.chunk_size = 100;
  auto file = write_with(o, [](McapWriter& w) {
    auto a = w.add_channel(0, "/a", "json");
    auto b = w.add_channel(0, "/b", "json");
    for (int i = 0; i < 20; ++i) w.write_message(i % 2 ? a : b, 1000 - i, 0, testing::to_bytes("message"));
  });
  core::MemorySource source(file);
  auto reader = IndexedReader::open(source);
  ASSERT_TRUE(reader->has_index());
  for (const auto& ci : reader->chunk_indexes()) {
    EXPECT_TRUE(ci.message_index_offsets.empty());
    EXPECT_EQ(ci.message_index_length, 0u);
  }
  ReadFilter f;
  f.topics = {"/a"};
  auto got = testing::read_indexed(file, f);
  ASSERT_EQ(got.size(), 10u);
  EXPECT_TRUE(
      std::is_sorted(got.begin(), got.end(), [](auto& x, auto& y) { return x.log_time < y.log_time; }));
}

TEST(McapWriter, MessageLargerThanTheChunkSizeRoundTrips) {
  WriterOptions o;
  o.chunk_size = 1000;
  std::vector<std::byte> big(50000, std::byte{7});
  auto file = write_with(o, [&](McapWriter& w) {
    auto c = w.add_channel(0, "/a", "raw");
    w.write_message(c, 1, 1, testing::to_bytes("small"));
    w.write_message(c, 2, 2, big);
    w.write_message(c, 3, 3, testing::to_bytes("small"));
  });
  auto r = testing::read_stream(file);
  ASSERT_EQ(r.messages.size(), 3u);
  EXPECT_EQ(r.messages[1].data, big);
  EXPECT_EQ(testing::read_indexed(file).size(), 3u);
}

TEST(McapWriter, ExtremeTimestampsAreIndexedAndReadBack) {
  // Times 0 and 2^64-1 are valid: neither may be mistaken for "no messages" or fall outside the
  // default (unbounded) query window.
  const uint64_t max = std::numeric_limits<uint64_t>::max();
  auto file = write_with({}, [&](McapWriter& w) {
    auto c = w.add_channel(0, "/a", "raw");
    w.write_message(c, max, max, testing::to_bytes("last"));
    w.write_message(c, 0, 0, testing::to_bytes("first"));
  });
  core::MemorySource source(file);
  auto reader = IndexedReader::open(source);
  ASSERT_EQ(reader->chunk_indexes().size(), 1u);
  EXPECT_EQ(reader->chunk_indexes()[0].message_start_time, 0u);
  EXPECT_EQ(reader->chunk_indexes()[0].message_end_time, max);
  EXPECT_EQ(reader->statistics()->message_end_time, max);
  auto got = testing::read_indexed(file);
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].log_time, 0u);
  EXPECT_EQ(got[1].log_time, max);
  ReadFilter tail;
  tail.start_ns = max;
  EXPECT_EQ(testing::read_indexed(file, tail).size(), 1u);
}

}  // namespace
}  // namespace auvkit::log
