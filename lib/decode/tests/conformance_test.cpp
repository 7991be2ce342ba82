// One conformance suite that every decoder passes (STYLE.md §12): a clean input has no skipped record; a
// cut at any byte keeps every complete record before it and counts at most the cut one; garbage lines
// inserted anywhere are each counted, with their offsets, and every good record is still there, unchanged;
// short reads from a pipe give the same messages; an empty input gives nothing and does not throw.
#include <gtest/gtest.h>

#include <functional>
#include <optional>
#include <random>

#include "decode/nmea.h"
#include "decode/tests/test_util.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

// A clean NMEA log: a date first (so that any prefix is stamped like the whole), then 60 one-second epochs.
std::vector<std::byte> nmea_log() {
  std::string s = nmea_sentence("GPZDA,120000.00,30,05,2022,00,00") + "\r\n";
  for (int i = 0; i < 60; ++i) {
    char t[16], lat[32];
    std::snprintf(t, sizeof t, "12%02d%02d.00", i / 60, i % 60);
    std::snprintf(lat, sizeof lat, "4828.%05d", 73142 + 59 * i);
    s += nmea_sentence(std::string("GPGGA,") + t + "," + lat +
                       ",N,06830.88048,W,4,12,0.8,2.345,M,-18.123,M,1.0,0031") +
         "\r\n";
    s += nmea_sentence(std::string("GPRMC,") + t + ",A," + lat +
                       ",N,06830.88048,W,3.2,274.1,300522,15.6,W,R") +
         "\r\n";
    s += nmea_sentence("HEHDT," + std::to_string(270 + i % 10) + ".5,T") + "\r\n";
    s += nmea_sentence(std::string("PASHR,") + t + ",274.07,T,-1.25,+0.50,+0.03,0.020,0.020,0.050,2,1") +
         "\r\n";
  }
  return test::bytes(s);
}

struct Case {
  std::string name;
  std::string decoder;
  // The input, or nullopt when its data is absent (the test skips).
  std::function<std::optional<std::vector<std::byte>>()> load;
  std::vector<std::string> sets;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name << " (" << c.decoder << ")"; }

std::optional<std::vector<std::byte>> sample(const char* name) {
  const auto p = testing::source_dir() / "data-samples/nav" / name;
  if (!std::filesystem::exists(p)) return std::nullopt;
  return test::file_bytes(p);
}

std::optional<std::vector<std::byte>> shared(const char* name) {
  const auto p = testing::shared_data(name);
  if (p.empty()) return std::nullopt;
  return test::file_bytes(p);
}

std::vector<Case> cases() {
  return {
      {"HydroblockGnss", "nav.hydroblock", [] { return sample("2022.05.30_201358_gnss.txt"); }, {}},
      {"HydroblockSonar", "nav.hydroblock", [] { return sample("2022.05.30_201358_sonar.txt"); }, {}},
      {"DvlA50",
       "nav.dvl-a50",
       [] { return shared("real/nav/dvl-a50_out20210528_straight+turn360.jsonl"); },
       {"nav.dvl-a50.start_time=2021-05-28T12:00:00Z"}},
      {"Nmea", "nav.nmea", [] { return std::optional(nmea_log()); }, {}},
      {"CsvOfHydroblockGnss", "nav.csv", [] { return sample("2022.05.30_201358_gnss.txt"); }, {}},
  };
}

class DecoderConformance : public ::testing::TestWithParam<Case> {
 protected:
  void SetUp() override {
    auto in = GetParam().load();
    if (!in) GTEST_SKIP() << "data absent for " << GetParam().name;
    input_ = std::move(*in);
    whole_ = run(input_);
  }
  std::unique_ptr<test::Decoded> run(std::span<const std::byte> bytes, size_t max_read = 0) const {
    return test::decode(GetParam().decoder, bytes, {.sets = GetParam().sets, .max_read = max_read});
  }
  std::vector<std::byte> input_;
  std::unique_ptr<test::Decoded> whole_;
};

TEST_P(DecoderConformance, CleanInputHasNoSkippedRecord) {
  EXPECT_EQ(whole_->stats.skipped, 0u);
  EXPECT_EQ(whole_->summary.skipped_count(), 0u);
  EXPECT_GT(whole_->messages().size(), 10u);
  EXPECT_EQ(whole_->stats.messages, whole_->messages().size());
}

TEST_P(DecoderConformance, CutAtAnyByteKeepsEveryCompleteRecordBeforeTheCut) {
  // Cuts after the first line: a header cut in two is a different matter (nav.csv cannot map it: exit 3).
  size_t first_line = 0;
  while (first_line < input_.size() && input_[first_line] != std::byte{'\n'}) ++first_line;
  std::mt19937 rng(42);
  std::vector<size_t> cuts;
  for (int i = 0; i < 25; ++i) cuts.push_back(first_line + 1 + rng() % (input_.size() - first_line - 1));
  for (size_t cut : cuts) {
    const std::span<const std::byte> part(input_.data(), cut);
    // The same prefix ending at its last complete line: nothing in it is damaged.
    size_t whole_lines = cut;
    while (whole_lines > 0 && input_[whole_lines - 1] != std::byte{'\n'}) --whole_lines;
    auto complete = run(std::span<const std::byte>(input_.data(), whole_lines));
    auto cut_off = run(part);
    EXPECT_EQ(complete->stats.skipped, 0u) << "cut at " << cut;
    ASSERT_LE(complete->messages().size(), whole_->messages().size());
    for (size_t i = 0; i < complete->messages().size(); ++i) {
      ASSERT_TRUE(test::same_message(complete->messages()[i], whole_->messages()[i]))
          << "cut " << cut << " message " << i;
    }
    // The cut line is either still a whole record (a number cut after a digit) or skipped and counted.
    EXPECT_LE(cut_off->stats.skipped, 1u) << "cut at " << cut;
    ASSERT_GE(cut_off->messages().size(), complete->messages().size()) << "cut at " << cut;
    EXPECT_LE(cut_off->messages().size(), complete->messages().size() + 2) << "cut at " << cut;
    for (size_t i = 0; i < complete->messages().size(); ++i) {
      ASSERT_TRUE(test::same_message(cut_off->messages()[i], complete->messages()[i]))
          << "cut " << cut << " message " << i;
    }
  }
}

TEST_P(DecoderConformance, InsertedGarbageLinesAreCountedWithTheirOffsetsAndEveryRecordKept) {
  std::vector<size_t> starts;  // line starts after the first line
  for (size_t i = 0; i + 1 < input_.size(); ++i)
    if (input_[i] == std::byte{'\n'}) starts.push_back(i + 1);
  std::mt19937 rng(7);
  std::vector<size_t> at;
  for (int i = 0; i < 5; ++i) at.push_back(starts[rng() % starts.size()]);
  std::sort(at.begin(), at.end());
  at.erase(std::unique(at.begin(), at.end()), at.end());
  const std::string garbage = "@@ \x01 not a record @@\n";
  std::vector<std::byte> damaged;
  std::vector<uint64_t> offsets;
  size_t from = 0;
  for (size_t a : at) {
    damaged.insert(damaged.end(), input_.begin() + from, input_.begin() + a);
    offsets.push_back(damaged.size());
    const auto g = test::bytes(garbage);
    damaged.insert(damaged.end(), g.begin(), g.end());
    from = a;
  }
  damaged.insert(damaged.end(), input_.begin() + from, input_.end());
  auto d = run(damaged);
  EXPECT_EQ(d->stats.skipped, at.size());
  ASSERT_EQ(d->summary.issues().size(), at.size());
  for (size_t i = 0; i < at.size(); ++i) EXPECT_EQ(d->summary.issues()[i].offset, offsets[i]) << i;
  std::string why;
  EXPECT_TRUE(test::same_messages(d->messages(), whole_->messages(), &why)) << why;
}

TEST_P(DecoderConformance, ShortReadsFromAPipeGiveTheSameMessages) {
  auto d = run(input_, 7);
  std::string why;
  EXPECT_TRUE(test::same_messages(d->messages(), whole_->messages(), &why)) << why;
  EXPECT_EQ(d->stats.skipped, 0u);
}

TEST_P(DecoderConformance, EmptyInputGivesNothing) {
  auto d = run({});
  EXPECT_TRUE(d->messages().empty());
  EXPECT_EQ(d->stats.skipped, 0u);
}

INSTANTIATE_TEST_SUITE_P(EveryDecoder, DecoderConformance, ::testing::ValuesIn(cases()),
                         [](const auto& info) { return info.param.name; });

}  // namespace
}  // namespace auvkit::decode
