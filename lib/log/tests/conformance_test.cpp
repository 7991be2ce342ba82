// The MCAP conformance inputs (../shared/data/mcap-conformance, see SOURCES.md there): for every file the
// streamed reader's record list, dumped as JSON, equals NAME.json; the indexed reader agrees with it.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>

#include "core/error.h"
#include "core/io.h"
#include "log/mcap.h"
#include "log/tests/test_util.h"
#include "testing/testing.h"

namespace auvkit::log {
namespace {

namespace fs = std::filesystem;
using testing::CapturedMessage;

constexpr const char* kDir = "mcap-conformance";

std::vector<std::string> conformance_files() {
  std::vector<std::string> names;
  fs::path dir = auvkit::testing::shared_data(kDir);
  if (dir.empty()) return names;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    if (entry.path().extension() == ".mcap") names.push_back(fs::relative(entry.path(), dir).string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

nlohmann::json load_json(const fs::path& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

class Conformance : public ::testing::TestWithParam<std::string> {};

TEST(ConformanceCorpus, HasAll416Files) {
  AUVKIT_REQUIRE_SHARED(dir, kDir);
  EXPECT_EQ(conformance_files().size(), 416u);
}

TEST_P(Conformance, StreamedRecordsEqualExpectedJsonAndIndexAgrees) {
  AUVKIT_REQUIRE_SHARED(dir, kDir);
  const fs::path mcap = dir / GetParam();
  fs::path json_path = mcap;
  json_path.replace_extension(".json");
  const nlohmann::json expected = load_json(json_path);
  std::set<std::string> features;
  for (const auto& f : expected["meta"]["variant"]["features"]) features.insert(f.get<std::string>());

  const std::vector<std::byte> bytes = core::read_file(mcap.string());

  // Streamed, as from a pipe: every record in file order, chunks expanded, Chunk/MessageIndex not listed.
  core::MemorySource pipe(bytes, mcap.string(), /*seekable=*/false);
  StreamReader reader(pipe);
  nlohmann::json records = nlohmann::json::array();
  std::vector<CapturedMessage> streamed;
  while (auto record = reader.next_record()) {
    if (std::holds_alternative<MessageIndex>(*record) || std::holds_alternative<Chunk>(*record)) continue;
    if (const auto* m = std::get_if<Message>(&*record)) {
      streamed.push_back({reader.channels().at(m->channel_id).topic,
                          m->sequence,
                          m->log_time,
                          m->publish_time,
                          {m->data.begin(), m->data.end()},
                          0});
    }
    records.push_back(testing::dump_record(*record));
  }
  ASSERT_FALSE(reader.damage()) << to_string(*reader.damage());
  EXPECT_TRUE(reader.complete());
  ASSERT_EQ(records.size(), expected["records"].size());
  for (size_t i = 0; i < records.size(); ++i) {
    EXPECT_EQ(records[i], expected["records"][i]) << "record " << i;
  }

  // Indexed: through the summary where the file has one.
  core::MemorySource file(bytes, mcap.string(), /*seekable=*/true);
  auto indexed = IndexedReader::open(file);
  const auto& footer_fields = expected["records"].back()["fields"];
  bool has_summary = false;
  for (const auto& f : footer_fields) {
    if (f[0] == "summary_start") has_summary = f[1] != "0";
  }
  EXPECT_EQ(indexed->summary_present(), has_summary) << indexed->index_problem();
  const bool chunk_indexed = features.count("ch") && features.count("chx");
  if (chunk_indexed) {
    ASSERT_TRUE(indexed->has_index()) << indexed->index_problem();
    std::vector<CapturedMessage> via_index;
    indexed->read_messages({}, [&](const MessageView& m) {
      via_index.push_back(testing::capture(m));
      return true;
    });
    std::vector<CapturedMessage> by_time = streamed;
    std::stable_sort(by_time.begin(), by_time.end(),
                     [](const auto& a, const auto& b) { return a.log_time < b.log_time; });
    EXPECT_EQ(via_index, by_time);
    // The summary's indexes and statistics equal the expected records.
    std::vector<nlohmann::json> expected_indexes;
    for (const auto& r : expected["records"]) {
      if (r["type"] == "ChunkIndex") expected_indexes.push_back(r);
    }
    ASSERT_EQ(indexed->chunk_indexes().size(), expected_indexes.size());
    for (size_t i = 0; i < expected_indexes.size(); ++i) {
      EXPECT_EQ(testing::dump_record(indexed->chunk_indexes()[i]), expected_indexes[i]);
    }
  } else if (!indexed->has_index()) {
    EXPECT_FALSE(indexed->index_problem().empty());
  }
  for (const auto& r : expected["records"]) {
    if (r["type"] == "Statistics") {
      ASSERT_TRUE(indexed->statistics().has_value());
      EXPECT_EQ(testing::dump_record(*indexed->statistics()), r);
    }
  }
  // Messages outside chunks cannot be indexed: the reader must say so rather than return nothing.
  if (!features.count("ch") && !streamed.empty()) {
    EXPECT_FALSE(indexed->has_index());
  }
}

std::string param_name(const ::testing::TestParamInfo<std::string>& info) {
  std::string name = fs::path(info.param).stem().string();
  for (char& c : name) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return name;
}

INSTANTIATE_TEST_SUITE_P(Mcap, Conformance, ::testing::ValuesIn(conformance_files()), param_name);
GTEST_ALLOW_UNINSTANTIATED_PARAMETERIZED_TEST(Conformance);

}  // namespace
}  // namespace auvkit::log
