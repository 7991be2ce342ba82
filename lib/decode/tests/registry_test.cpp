// The registry: what it lists, and that probing by content picks the right decoder for every real file
// and no decoder for the files of other formats.
#include <gtest/gtest.h>

#include <algorithm>

#include <filesystem>

#include "decode/decoders.h"
#include "decode/tests/test_util.h"
#include "testing/testing.h"

namespace auvkit::decode {
namespace {

DecoderInfo minimal_info(const std::string& id) {
  DecoderInfo d;
  d.id = id;
  d.description = "test";
  d.probe = [](std::span<const std::byte>) { return Confidence::kNone; };
  d.create = [](core::ByteSource&, const DecodeContext&) -> std::unique_ptr<Decoder> { return nullptr; };
  return d;
}

TEST(Registry, ListsTheNavigationDecodersWithDescriptionsDocsAndOptions) {
  const auto& reg = registry();
  // The first four and the generic nav.csv last; the sonar decoders of issue 4 come in between.
  const auto ids = reg.ids();
  ASSERT_GE(ids.size(), 5u);
  EXPECT_EQ(std::vector<std::string>(ids.begin(), ids.begin() + 4),
            (std::vector<std::string>{"nav.hydroblock", "nav.dvl-a50", "nav.nmea", "xtf"}));
  EXPECT_EQ(ids.back(), "nav.csv");
  EXPECT_NE(std::find(ids.begin(), ids.end(), "kongsberg.all"), ids.end());
  for (const auto& d : reg.decoders()) {
    EXPECT_FALSE(d.description.empty()) << d.id;
    EXPECT_NE(d.docs.find("docs/"), std::string::npos) << d.id;
    EXPECT_FALSE(d.topics.empty()) << d.id;
    EXPECT_TRUE(d.streams) << d.id;
    for (const auto& o : d.options.specs()) EXPECT_EQ(o.key.rfind(d.id + ".", 0), 0u) << o.key;
  }
  EXPECT_NE(reg.options().find_key("nav.csv.time_column"), nullptr);
  EXPECT_NE(reg.options().find_key("nav.dvl-a50.start_time"), nullptr);
  const auto j = reg.to_json();
  ASSERT_EQ(j.size(), ids.size());
  EXPECT_EQ(j[2]["id"], "nav.nmea");
  EXPECT_TRUE(j[2]["options"].is_array());
  EXPECT_NE(reg.list_text().find("nav.dvl-a50"), std::string::npos);
}

TEST(Registry, DefaultOptionValuesAreValid) {
  // Every decoder's defaults pass their own rules (OptionTable::add checks), and decoders start with them.
  core::OptionValues values(registry().options());
  for (const auto& o : registry().options().specs())
    EXPECT_EQ(core::validate_option(o, o.default_value), "") << o.key;
  EXPECT_EQ(values.get_string("nav.nmea.fixes"), "auto");
}

TEST(Registry, DuplicateIdsAndForeignOptionKeysAreRejected) {
  Registry reg;
  reg.add(minimal_info("x.a"));
  EXPECT_THROW(reg.add(minimal_info("x.a")), std::logic_error);
  DecoderInfo bad = minimal_info("x.b");
  core::OptionSpec o;
  o.key = "other.key";
  bad.options.add(o);
  EXPECT_THROW(reg.add(bad), std::logic_error);
}

struct RealFile {
  const char* path;
  const char* decoder;
};

TEST(Registry, ProbePicksTheRightDecoderForEveryRealNavigationFile) {
  const RealFile files[] = {
      {"real/nav/hydroblock_2022.05.30_201358_gnss.txt", "nav.hydroblock"},
      {"real/nav/hydroblock_2022.05.30_201358_sonar.txt", "nav.hydroblock"},
      {"real/nav/dvl-a50_out20210528_straight+turn360.jsonl", "nav.dvl-a50"},
  };
  for (const auto& f : files) {
    AUVKIT_REQUIRE_SHARED(path, f.path);
    auto all = test::file_bytes(path);
    all.resize(std::min(all.size(), kProbeBytes));
    const auto matches = registry().probe(all);
    ASSERT_FALSE(matches.empty()) << f.path;
    EXPECT_EQ(matches.front().decoder->id, f.decoder) << f.path;
    EXPECT_EQ(matches.front().confidence, Confidence::kCertain) << f.path;
    // The other specific decoders reject it; the generic CSV reader may at most say "low".
    for (const auto& d : registry().decoders()) {
      if (d.id == f.decoder) continue;
      const Confidence c = d.probe(all);
      if (d.id == "nav.csv")
        EXPECT_LE(static_cast<int>(c), static_cast<int>(Confidence::kLow)) << f.path;
      else
        EXPECT_EQ(c, Confidence::kNone) << d.id << " claims " << f.path;
    }
  }
}

TEST(Registry, NoNavigationDecoderClaimsTheBinarySonarFiles) {
  AUVKIT_REQUIRE_SHARED(dir, "real");
  int files = 0;
  for (const char* sub : {"xtf", "gsf", "kongsberg", "oculus"}) {
    if (!std::filesystem::exists(dir / sub)) continue;
    for (const auto& e : std::filesystem::directory_iterator(dir / sub)) {
      auto head = test::file_bytes(e.path());
      head.resize(std::min(head.size(), kProbeBytes));
      for (const auto& m : registry().probe(head)) {
        // The sonar decoders may claim their own files; no navigation decoder may.
        EXPECT_NE(m.decoder->id.rfind("nav.", 0), 0u) << e.path() << " claimed by " << m.decoder->id;
      }
      ++files;
    }
  }
  EXPECT_GT(files, 0);
}

TEST(Registry, EmptyAndBinaryHeadsMatchNothing) {
  EXPECT_TRUE(registry().probe({}).empty());
  std::vector<std::byte> zeros(4096);
  EXPECT_TRUE(registry().probe(zeros).empty());
  EXPECT_TRUE(registry().probe(test::bytes("hello world\nthis is prose, not a log.\n")).empty());
}

TEST(Registry, PrefixSourceReplaysTheProbedHeadThenTheRest) {
  const auto all = test::bytes("0123456789abcdef");
  core::MemorySource pipe(all, "<pipe>", false);
  auto head = read_head(pipe, 5);
  EXPECT_EQ(test::text(head), "01234");
  PrefixSource replay(std::move(head), pipe);
  char buf[32];
  const size_t n = core::read_fully(replay, buf, sizeof buf);
  EXPECT_EQ(std::string(buf, n), "0123456789abcdef");
  EXPECT_EQ(replay.position(), 16u);
}

}  // namespace
}  // namespace auvkit::decode
