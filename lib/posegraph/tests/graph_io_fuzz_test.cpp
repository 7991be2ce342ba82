// Runs the graph readers' fuzz entry point under ctest: over small graphs of every format and fixed-seed
// mutations of them (byte flips, truncations, insertions of digits and separators, deletions), and over
// the heads of real benchmark files. The harness aborts on a broken promise, so the test fails by
// crashing.
#include <gtest/gtest.h>

#include <fstream>
#include <random>
#include <sstream>

#include "posegraph/graph_io.h"
#include "testing/testing.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace auvkit::posegraph {
namespace {

enum Format : char { kG2o = 0, kToro = 1, kIsam = 2 };

void run(char format, const std::string& file) {
  std::string input(1, format);
  input += file;
  LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(input.data()), input.size());
}

// Characters the format is made of: what a damaged file is likely to hold (the NUL is meant).
constexpr std::string_view kInsertable{"\n\r \t#-+9.0e\0", sizeof "\n\r \t#-+9.0e\0" - 1};

std::string mutate(std::string v, std::mt19937& rng) {
  return testing::mutate_text(std::move(v), rng, kInsertable);
}

std::vector<std::pair<char, std::string>> seeds() {
  return {
      {kG2o,
       "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0.1\nVERTEX_SE2 2 2 0.1 0.2\nVERTEX_XY 10 1 1\n"
       "EDGE_SE2 0 1 1 0 0.1 10 0 0 10 0 20\nEDGE_SE2 1 2 1 0.1 0.1 10 1 0 10 0 20\n"
       "EDGE_SE2 2 0 -2 0 -0.2 5 0 0 5 0 5\nEDGE_SE2_XY 0 10 1 1 4 0 4\nFIX 0\n"},
      {kG2o,
       "PARAMS_SE3OFFSET 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nVERTEX_SE3:QUAT 1 1 0 0 0 0 0.1 "
       "0.995\n"
       "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0.1 0.995 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 4 0 0 4 0 4\n"
       "EDGE_SE3_TRACKXYZ 1 7 0 1 2 3 1 0 0 1 0 1\n"},
      {kG2o, "EDGE_SE2 0 1 1 0 0.1 10 0 0 10 0 20\nEDGE_SE2 1 2 1 0 0.1 10 0 0 10 0 20\n"},
      {kToro,
       "VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nVERTEX2 2 2 0 0\nEDGE2 0 1 1 0 0 1 0 1 1 0 0\n"
       "EDGE2 2 1 -1 0 0 1 0 1 1 0 0\nEQUIV 2 0\n"},
      {kIsam,
       "ODOMETRY 0 1 1 0 0.1 10 0 0 10 0 20\nLANDMARK 1 0 2 1 3 0 3\nEDGE2 1 2 1 0 0 1 0 0 1 0 1\n"
       "EDGE2 2 0 -2 0 0 1 0 0 1 0 1\nLANDMARK 2 0 1 1 3 0 3\n"},
      {kIsam,
       "EDGE3 0 1 1 0 0 0 0 0.1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 2 0 0 2 0 2\nEDGE3 1 2 1 0 0 0.1 0 0\n"
       "POINT3 2 0 1 2 3 1 0 0 1 0 1\n"},
  };
}

TEST(GraphIoFuzzCorpus, SeedsAndTheirMutationsKeepThePromises) {
  const auto corpus = seeds();
  // Every seed is a valid graph, so the mutations start from files that parse.
  for (const auto& [format, text] : corpus) {
    std::istringstream in(text);
    const PoseGraph g = read_graph(in, "seed", static_cast<GraphFormat>(format));
    EXPECT_GE(g.edges.size(), 1u) << text;
  }
  std::mt19937 rng(20261213);
  for (const auto& [format, text] : corpus) {
    run(format, text);
    for (int i = 0; i < 400; ++i) {
      std::string m = text;
      for (int k = 0, n = 1 + static_cast<int>(rng() % 3); k < n; ++k) m = mutate(m, rng);
      run(format, m);
      run(static_cast<char>((format + 1) % 3), m);  // the same bytes read as another format
    }
  }
}

TEST(GraphIoFuzzCorpus, HeadsOfRealFilesAndTheirMutationsKeepThePromises) {
  AUVKIT_REQUIRE_SHARED(torus, "posegraph/se-sync/torus3D.g2o");
  AUVKIT_REQUIRE_SHARED(trees, "posegraph/isam/cityTrees10000.txt");
  AUVKIT_REQUIRE_SHARED(w100, "posegraph/gtsam/w100.graph");
  const std::pair<char, std::filesystem::path> files[] = {{kG2o, torus}, {kIsam, trees}, {kToro, w100}};
  std::mt19937 rng(7);
  for (const auto& [format, path] : files) {
    std::ifstream in(path);
    std::string head, line;
    for (int i = 0; i < 150 && std::getline(in, line); ++i) head += line + "\n";
    run(format, head);
    for (int i = 0; i < 60; ++i) run(format, mutate(head, rng));
  }
}

}  // namespace
}  // namespace auvkit::posegraph
