// Damaged files: cut at every byte (small file) or at hundreds of spread positions (larger ones), and
// with fixed-seed random byte corruptions. The streamed reader must return exactly the messages of the
// chunks wholly before the damage (nothing good lost, nothing bad returned), report the damage, and
// recover() must turn what is left into a valid indexed file with those messages.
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

// Where each message of an intact file lives, from the file's own top-level records.
struct Layout {
  std::vector<std::byte> file;
  std::vector<CapturedMessage> messages;  // in file order
  std::vector<uint64_t> chunk_end;        // per message: offset just past its chunk record
  struct ChunkSpan {
    uint64_t start, protected_from, end;  // protected_from: first byte after the chunk's time fields
  };
  std::vector<ChunkSpan> chunks;
  uint64_t summary_start = 0;
};

Layout make_layout(Compression compression, int pings, int samples, uint64_t chunk_size) {
  WriterOptions o;
  o.compression = compression;
  o.chunk_size = chunk_size;
  testing::MissionSpec spec;
  spec.pings = pings;
  spec.samples_per_ping = samples;
  spec.nav_per_ping = 2;
  testing::Mission mission = testing::write_mission(spec, o);
  Layout layout;
  layout.file = std::move(mission.file);
  std::map<uint64_t, uint64_t> chunk_length;
  for (const auto& r : testing::walk_top_level(layout.file)) {
    if (r.opcode == static_cast<uint8_t>(Opcode::kChunk)) {
      chunk_length[r.offset] = r.length;
      // opcode(1) length(8) message_start_time(8) message_end_time(8): the times are not CRC-protected.
      layout.chunks.push_back({r.offset, r.offset + 25, r.offset + r.length});
    }
    if (r.opcode == static_cast<uint8_t>(Opcode::kDataEnd)) layout.summary_start = r.offset + r.length;
  }
  auto intact = testing::read_stream(layout.file);
  EXPECT_TRUE(intact.complete);
  EXPECT_EQ(intact.messages, mission.messages);
  layout.messages = intact.messages;
  for (const auto& m : layout.messages) {
    EXPECT_TRUE(chunk_length.count(m.offset));
    layout.chunk_end.push_back(m.offset + chunk_length[m.offset]);
  }
  EXPECT_GT(layout.chunks.size(), 4u);
  return layout;
}

// Messages whose chunk ends at or before `pos`: what must survive damage at byte `pos`.
size_t messages_before(const Layout& layout, uint64_t pos) {
  size_t n = 0;
  while (n < layout.messages.size() && layout.chunk_end[n] <= pos) ++n;
  return n;
}

std::vector<CapturedMessage> sorted_by_time(std::vector<CapturedMessage> v) {
  std::stable_sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
  return v;
}

// recover() on a damaged input gives a file that reads back complete, indexed, with `expected`.
void expect_recovers_to(std::span<const std::byte> damaged, const std::vector<CapturedMessage>& expected,
                        const std::string& context) {
  core::MemorySource in(damaged, "damaged", false);
  core::MemorySink out;
  RecoverSummary summary = recover(in, out, WriterOptions{});
  EXPECT_EQ(summary.messages, expected.size()) << context;
  auto reread = testing::read_stream(out.bytes());
  EXPECT_FALSE(reread.damage) << context;
  EXPECT_TRUE(reread.complete) << context;
  EXPECT_EQ(reread.messages, expected) << context;
  EXPECT_EQ(testing::read_indexed(out.bytes()), sorted_by_time(expected)) << context;
}

void check_cut(const Layout& layout, uint64_t cut, bool with_recover) {
  std::span<const std::byte> prefix(layout.file.data(), cut);
  const std::string context = "cut at " + std::to_string(cut) + " of " + std::to_string(layout.file.size());
  auto piped = testing::read_stream(prefix, false);
  if (cut < kMagic.size()) {
    EXPECT_TRUE(piped.threw) << context;  // not even the magic: an InputError, not Damage
    return;
  }
  ASSERT_FALSE(piped.threw) << context;
  const size_t keep = messages_before(layout, cut);
  const std::vector<CapturedMessage> expected(layout.messages.begin(), layout.messages.begin() + keep);
  ASSERT_EQ(piped.messages, expected) << context;
  ASSERT_TRUE(piped.damage) << context;
  EXPECT_LE(piped.damage->offset, cut) << context << ": " << piped.damage->what;
  EXPECT_FALSE(piped.complete) << context;
  // A seekable source detects over-long records from the size instead of by reading: same outcome.
  auto seekable = testing::read_stream(prefix, true);
  EXPECT_EQ(seekable.messages.size(), expected.size()) << context;
  ASSERT_TRUE(seekable.damage) << context;
  EXPECT_EQ(seekable.damage->offset, piped.damage->offset) << context;
  if (with_recover) expect_recovers_to(prefix, expected, context);
}

TEST(Damage, SmallFileCutAtEveryByteKeepsEveryWholeChunk) {
  Layout layout = make_layout(Compression::kZstd, 14, 48, 1024);
  ASSERT_LT(layout.file.size(), 20000u);
  for (uint64_t cut = 0; cut < layout.file.size(); ++cut) {
    check_cut(layout, cut, /*with_recover=*/cut % 5 == 0);
    if (::testing::Test::HasFatalFailure()) return;
  }
  auto whole = testing::read_stream(layout.file);
  EXPECT_TRUE(whole.complete);
  EXPECT_FALSE(whole.damage);
}

class DamageLarger : public ::testing::TestWithParam<Compression> {};

TEST_P(DamageLarger, CutsAtSpreadPositionsKeepEveryWholeChunk) {
  Layout layout = make_layout(GetParam(), 120, 1024, 32 << 10);
  std::mt19937_64 rng(11);
  std::vector<uint64_t> cuts;
  for (int i = 0; i < 250; ++i) cuts.push_back(8 + rng() % (layout.file.size() - 8));
  // Right at, just before and just after every chunk boundary, where off-by-one errors live.
  for (const auto& c : layout.chunks) {
    for (int64_t d : {-1, 0, 1, 9, 10})
      cuts.push_back(static_cast<uint64_t>(static_cast<int64_t>(c.end) + d));
  }
  for (uint64_t cut : cuts) {
    if (cut >= layout.file.size()) continue;
    check_cut(layout, cut, /*with_recover=*/cut % 4 == 0);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

// One corrupted byte at `pos` (value changed). Every byte of an auvkit file is covered by a CRC, a
// framing check or the magic, so damage is always reported. Where it is reported depends on what was hit:
// inside a chunk's CRC-protected part, at that chunk; in a length field, where the framing breaks;
// elsewhere in the data section possibly only at DataEnd (data-section CRC).
void check_corruption(const Layout& layout, uint64_t pos, std::byte value) {
  std::vector<std::byte> bad = layout.file;
  bad[pos] = value;
  const std::string context = "byte " + std::to_string(pos) + " set to " +
                              std::to_string(static_cast<int>(value)) + " in a file of " +
                              std::to_string(bad.size());
  auto result = testing::read_stream(bad, pos % 2 == 0);
  if (pos < kMagic.size()) {
    EXPECT_TRUE(result.threw) << context;
    return;
  }
  ASSERT_FALSE(result.threw) << context;
  ASSERT_TRUE(result.damage) << context << ": corruption went unnoticed";

  // Nothing bad returned: the messages are originals, in order (a subsequence of the file's messages).
  size_t j = 0;
  for (const auto& m : result.messages) {
    while (j < layout.messages.size() && !(layout.messages[j] == m)) ++j;
    ASSERT_LT(j, layout.messages.size()) << context << ": a message that was never written";
    ++j;
  }
  // Nothing good lost: every message of a chunk wholly before the damaged byte.
  const size_t keep = messages_before(layout, pos);
  ASSERT_GE(result.messages.size(), keep) << context;
  for (size_t i = 0; i < keep; ++i) ASSERT_EQ(result.messages[i], layout.messages[i]) << context;

  for (const auto& c : layout.chunks) {
    if (pos >= c.protected_from && pos < c.end) {
      // Chunk payload, sizes, compression or CRC: that chunk is rejected whole, and the damage is there.
      EXPECT_EQ(result.messages.size(), keep) << context;
      EXPECT_EQ(result.damage->offset, c.start) << context << ": " << result.damage->what;
    }
  }
  if (pos >= layout.summary_start) {
    EXPECT_EQ(result.messages, layout.messages) << context;
  }
  expect_recovers_to(bad, result.messages, context);
}

TEST_P(DamageLarger, RandomByteCorruptionsAreReportedAndLoseNothingBeforeThem) {
  Layout layout = make_layout(GetParam(), 60, 512, 16 << 10);
  std::mt19937_64 rng(5);
  for (int i = 0; i < 300; ++i) {
    uint64_t pos = rng() % layout.file.size();
    std::byte value = static_cast<std::byte>(static_cast<uint8_t>(layout.file[pos]) ^ (1 + rng() % 255));
    check_corruption(layout, pos, value);
    if (::testing::Test::HasFatalFailure()) return;
  }
}

TEST_P(DamageLarger, CorruptingEachChunkPayloadRejectsExactlyThatChunk) {
  Layout layout = make_layout(GetParam(), 60, 512, 16 << 10);
  for (const auto& c : layout.chunks) {
    uint64_t middle = (c.protected_from + c.end) / 2;
    check_corruption(layout, middle,
                     static_cast<std::byte>(static_cast<uint8_t>(layout.file[middle]) ^ 0x5A));
    check_corruption(layout, c.end - 1,
                     static_cast<std::byte>(static_cast<uint8_t>(layout.file[c.end - 1]) ^ 1));
    if (::testing::Test::HasFatalFailure()) return;
  }
}

INSTANTIATE_TEST_SUITE_P(Compressions, DamageLarger,
                         ::testing::Values(Compression::kNone, Compression::kLz4, Compression::kZstd),
                         [](const auto& info) {
                           return info.param == Compression::kNone
                                      ? std::string("none")
                                      : std::string(compression_name(info.param));
                         });

TEST(Damage, BadMagicThrowsInputErrorNamingTheFile) {
  std::vector<std::byte> junk = testing::to_bytes("PK\x03\x04 definitely a zip file");
  core::MemorySource source(junk, "survey.auv");
  try {
    StreamReader reader(source);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_EQ(e.file(), "survey.auv");
    EXPECT_EQ(e.offset(), 0u);
  }
  core::MemorySource again(junk, "survey.auv");
  EXPECT_THROW(IndexedReader::open(again), core::InputError);
}

TEST(Damage, HugeDeclaredLengthOnAPipeStopsAtTheLimitInsteadOfBufferingTheStream) {
  Layout layout = make_layout(Compression::kZstd, 10, 64, 1024);
  std::vector<std::byte> bad = layout.file;
  const uint64_t at = layout.chunks[1].start;
  wire::store_le<uint64_t>(bad.data() + at + 1, uint64_t{1} << 40);
  core::MemorySource pipe(bad, "pipe", false);
  StreamReader reader(pipe);
  MessageView view;
  size_t n = 0;
  while (reader.next_message(view)) ++n;
  EXPECT_EQ(n, messages_before(layout, at));
  ASSERT_TRUE(reader.damage());
  EXPECT_EQ(reader.damage()->offset, at);
  EXPECT_LT(reader.max_buffered_bytes(), size_t{4} << 20);
}

TEST(Damage, UnknownOpcodesAreDamageUnlessSkippingIsAsked) {
  // An extension record (opcode 0x80) between two messages of an unchunked file.
  WriterOptions o;
  o.use_chunks = false;
  o.summary = false;  // the inserted bytes would move the summary away from where the footer says
  core::MemorySink sink;
  McapWriter w(sink, o);
  auto c = w.add_channel(0, "/a", "json");
  w.write_message(c, 1, 1, testing::to_bytes("{}"));
  uint64_t at = w.bytes_written();
  w.close();
  std::vector<std::byte> file = sink.take();
  std::vector<std::byte> ext = {std::byte{0x80}, std::byte{3}, std::byte{0}, std::byte{0},
                                std::byte{0},    std::byte{0}, std::byte{0}, std::byte{0},
                                std::byte{0},    std::byte{1}, std::byte{2}, std::byte{3}};
  file.insert(file.begin() + static_cast<ptrdiff_t>(at), ext.begin(), ext.end());
  auto strict = testing::read_stream(file);
  ASSERT_TRUE(strict.damage);
  EXPECT_EQ(strict.damage->offset, at);
  EXPECT_EQ(strict.messages.size(), 1u);
  ReaderOptions lenient;
  lenient.skip_unknown_records = true;
  lenient.validate_crcs = false;  // the inserted bytes change the data-section CRC
  core::MemorySource source(file);
  StreamReader reader(source, lenient);
  bool saw_unknown = false;
  while (auto r = reader.next_record()) {
    if (auto* u = std::get_if<UnknownRecord>(&*r)) saw_unknown = u->opcode == 0x80 && u->data.size() == 3;
  }
  EXPECT_TRUE(saw_unknown);
  EXPECT_FALSE(reader.damage()) << to_string(*reader.damage());
  EXPECT_TRUE(reader.complete());
}

}  // namespace
}  // namespace auvkit::log
