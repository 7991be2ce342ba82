// Runs the fuzz entry point under ctest: over the conformance corpus, files auvkit writes, and fixed-seed
// mutations of both (byte flips, truncations, insertions, deletions, spliced lengths).
#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "core/io.h"
#include "log/tests/test_util.h"
#include "testing/testing.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);  // NOLINT: libFuzzer's name

namespace auvkit::log {
namespace {

void run(const std::vector<std::byte>& input) {
  // libFuzzer never passes a null pointer, even for empty input; an empty vector's data() may be null.
  static const uint8_t kEmpty = 0;
  LLVMFuzzerTestOneInput(input.empty() ? &kEmpty : reinterpret_cast<const uint8_t*>(input.data()), input.size());
}

std::vector<std::byte> mutate(std::vector<std::byte> v, std::mt19937& rng) {
  if (v.empty()) return v;
  auto pick = [&](size_t n) { return static_cast<size_t>(rng() % n); };
  switch (rng() % 6) {
    case 0:  // flip a few bytes
      for (int i = 0, n = 1 + pick(4); i < n; ++i) v[pick(v.size())] = static_cast<std::byte>(rng());
      break;
    case 1:  // truncate
      v.resize(pick(v.size()));
      break;
    case 2: {  // insert bytes
      size_t at = pick(v.size());
      v.insert(v.begin() + at, 1 + pick(16), static_cast<std::byte>(rng()));
      break;
    }
    case 3: {  // delete a range
      size_t at = pick(v.size());
      v.erase(v.begin() + at, v.begin() + std::min(v.size(), at + 1 + pick(32)));
      break;
    }
    case 4: {  // a huge or zero length where a record length might be
      size_t at = pick(v.size());
      uint64_t len = rng() % 2 ? ~uint64_t{0} >> pick(64) : 0;
      for (size_t i = 0; i < 8 && at + i < v.size(); ++i) v[at + i] = static_cast<std::byte>(len >> (8 * i));
      break;
    }
    default:  // duplicate a slice elsewhere (records out of place)
      if (v.size() > 64) {
        size_t from = pick(v.size() - 32), to = pick(v.size());
        std::vector<std::byte> slice(v.begin() + from, v.begin() + from + 32);
        v.insert(v.begin() + to, slice.begin(), slice.end());
      }
  }
  return v;
}

TEST(FuzzCorpus, ConformanceFilesAndTheirMutationsKeepTheReaderInvariants) {
  AUVKIT_REQUIRE_SHARED(dir, "mcap-conformance");
  std::mt19937 rng(2024);
  int files = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    if (entry.path().extension() != ".mcap") continue;
    auto bytes = core::read_file(entry.path().string());
    run(bytes);
    for (int i = 0; i < 4; ++i) run(mutate(bytes, rng));
    ++files;
  }
  EXPECT_EQ(files, 416);
}

TEST(FuzzCorpus, AuvkitFilesAndTheirMutationsKeepTheReaderInvariants) {
  std::mt19937 rng(7);
  for (Compression c : {Compression::kNone, Compression::kLz4, Compression::kZstd}) {
    WriterOptions o;
    o.compression = c;
    o.chunk_size = 2048;
    testing::MissionSpec spec;
    spec.pings = 12;
    spec.samples_per_ping = 64;
    auto file = testing::write_mission(spec, o).file;
    run(file);
    for (int i = 0; i < 300; ++i) run(mutate(file, rng));
  }
  run({});
  run(std::vector<std::byte>(kMagic.begin(), kMagic.end()));
  SUCCEED();  // the invariants abort the process when violated
}

}  // namespace
}  // namespace auvkit::log
