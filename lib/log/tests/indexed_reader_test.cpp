// IndexedReader behaviour beyond the round trips: merging overlapping chunks, declining files without a
// usable index, skipping damaged chunks.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>

#include "core/error.h"
#include "log/mcap.h"
#include "log/tests/test_util.h"
#include "log/wire.h"

namespace auvkit::log {
namespace {

using testing::CapturedMessage;

struct Written {
  std::vector<std::byte> file;
  std::vector<CapturedMessage> messages;
};

// Messages with times scattered over a window, so that consecutive chunks overlap in time.
Written write_scattered(uint64_t chunk_size, int count, uint64_t time_range = 5000) {
  Written w;
  core::MemorySink sink;
  WriterOptions o;
  o.chunk_size = chunk_size;
  McapWriter writer(sink, o);
  uint16_t a = writer.add_channel(0, "/a", "json");
  uint16_t b = writer.add_channel(0, "/b", "json");
  std::mt19937_64 rng(3);
  for (int i = 0; i < count; ++i) {
    uint64_t t = 1000 + rng() % time_range;  // many equal times too
    bool on_a = rng() % 3 != 0;
    auto data = testing::to_bytes("message " + std::to_string(i));
    writer.write_message(on_a ? a : b, t, t, data);
    w.messages.push_back({on_a ? "/a" : "/b", 0, t, t, data, 0});
  }
  writer.close();
  std::map<std::string, uint32_t> seq;
  for (auto& m : w.messages) m.sequence = seq[m.topic]++;
  w.file = sink.take();
  return w;
}

std::vector<CapturedMessage> by_time(std::vector<CapturedMessage> v) {
  std::stable_sort(v.begin(), v.end(), [](const auto& x, const auto& y) { return x.log_time < y.log_time; });
  return v;
}

TEST(IndexedReader, MergesOverlappingChunksInLogTimeOrderWithTiesInFileOrder) {
  Written w = write_scattered(300, 400);
  core::MemorySource source(w.file);
  auto reader = IndexedReader::open(source);
  ASSERT_TRUE(reader->has_index());
  ASSERT_GT(reader->chunk_indexes().size(), 20u);
  EXPECT_EQ(testing::read_indexed(w.file), by_time(w.messages));
  ReadFilter f;
  f.topics = {"/b"};
  f.start_ns = 2000;
  f.end_ns = 4000;
  std::vector<CapturedMessage> expected;
  for (const auto& m : by_time(w.messages)) {
    if (m.topic == "/b" && m.log_time >= 2000 && m.log_time < 4000) expected.push_back(m);
  }
  EXPECT_EQ(testing::read_indexed(w.file, f), expected);
  // Big chunks with a handful of distinct times: ties inside a chunk keep their file order too.
  Written ties = write_scattered(20000, 3000, 7);
  EXPECT_EQ(testing::read_indexed(ties.file), by_time(ties.messages));
}

TEST(IndexedReader, CursorStopsEarlyAndCursorsOfTwoFilesMerge) {
  Written x = write_scattered(500, 100);
  Written y = write_scattered(700, 80);
  core::MemorySource sx(x.file), sy(y.file);
  auto rx = IndexedReader::open(sx);
  auto ry = IndexedReader::open(sy);
  EXPECT_EQ(rx->read_messages({}, [](const MessageView&) { return false; }), 1u);
  uint64_t seen = 0;
  EXPECT_EQ(rx->read_messages({}, [&](const MessageView&) { ++seen; }), 100u);  // void callback: all
  EXPECT_EQ(seen, 100u);
  // Pull-style merge of two files by time, as `auvlog merge` does.
  auto cx = rx->messages(), cy = ry->messages();
  MessageView vx, vy;
  bool hx = cx->next(vx), hy = cy->next(vy);
  std::vector<uint64_t> merged;
  while (hx || hy) {
    if (hx && (!hy || vx.log_time <= vy.log_time)) {
      merged.push_back(vx.log_time);
      hx = cx->next(vx);
    } else {
      merged.push_back(vy.log_time);
      hy = cy->next(vy);
    }
  }
  EXPECT_EQ(merged.size(), 180u);
  EXPECT_TRUE(std::is_sorted(merged.begin(), merged.end()));
}

TEST(IndexedReader, APipeHasNoIndexAndSaysSo) {
  Written w = write_scattered(1000, 10);
  core::MemorySource pipe(w.file, "pipe", false);
  auto reader = IndexedReader::open(pipe);
  EXPECT_FALSE(reader->has_index());
  EXPECT_NE(reader->index_problem().find("seekable"), std::string::npos);
}

TEST(IndexedReader, ACutFileHasNoIndexAndSaysSo) {
  Written w = write_scattered(1000, 50);
  std::span<const std::byte> cut(w.file.data(), w.file.size() - 3);
  core::MemorySource source(cut);
  auto reader = IndexedReader::open(source);
  EXPECT_FALSE(reader->has_index());
  EXPECT_NE(reader->index_problem().find("footer"), std::string::npos);
}

TEST(IndexedReader, ACorruptSummaryIsNotTrusted) {
  Written w = write_scattered(1000, 50);
  core::MemorySource probe(w.file);
  uint64_t summary_start = IndexedReader::open(probe)->footer().summary_start;
  std::vector<std::byte> bad = w.file;
  bad[summary_start + 20] ^= std::byte{0x10};
  core::MemorySource source(bad);
  auto reader = IndexedReader::open(source);
  EXPECT_FALSE(reader->summary_present());
  EXPECT_FALSE(reader->has_index());
  EXPECT_NE(reader->index_problem().find("CRC"), std::string::npos);
}

TEST(IndexedReader, ADamagedChunkIsSkippedAndReportedWhileTheOthersAreRead) {
  Written w = write_scattered(400, 200);
  core::MemorySource probe(w.file);
  auto index = IndexedReader::open(probe)->chunk_indexes().at(3);
  std::vector<std::byte> bad = w.file;
  bad[index.chunk_start_offset + index.chunk_length - 2] ^= std::byte{0xFF};
  // What the damaged chunk held, from the intact file.
  std::vector<std::byte> held = IndexedReader::open(probe)->read_chunk_records(index);
  size_t in_chunk = 0;
  for (size_t pos = 0; pos < held.size();) {
    in_chunk += held[pos] == std::byte{5};
    pos += 9 + wire::load_le<uint64_t>(held.data() + pos + 1);
  }
  core::MemorySource source(bad);
  auto reader = IndexedReader::open(source);
  ASSERT_TRUE(reader->has_index());
  uint64_t n = reader->read_messages({}, [](const MessageView&) { return true; });
  EXPECT_EQ(n, w.messages.size() - in_chunk);
  EXPECT_EQ(reader->damaged_chunks(), 1u);
  ASSERT_TRUE(reader->damage());
  EXPECT_EQ(reader->damage()->offset, index.chunk_start_offset);
  EXPECT_THROW(reader->read_chunk_records(index), core::InputError);
}

TEST(IndexedReader, AnEmptyOrInvertedWindowReturnsNothingAndReadsNoChunk) {
  Written w = write_scattered(400, 100);
  core::MemorySource source(w.file);
  auto reader = IndexedReader::open(source);
  ReadFilter f;
  f.start_ns = 3000;
  f.end_ns = 3000;
  EXPECT_EQ(reader->read_messages(f, [](const MessageView&) { return true; }), 0u);
  f.topics = {"/nonexistent"};
  f.start_ns = 0;
  f.end_ns = UINT64_MAX;
  EXPECT_EQ(reader->read_messages(f, [](const MessageView&) { return true; }), 0u);
  EXPECT_EQ(reader->chunks_decompressed(), 0u);
}

}  // namespace
}  // namespace auvkit::log
