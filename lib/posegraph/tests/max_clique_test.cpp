#include "posegraph/max_clique.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "core/error.h"

namespace auvkit::posegraph {
namespace {

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

UndirectedGraph random_graph(std::size_t n, double p, std::mt19937_64& rng) {
  UndirectedGraph g(n);
  for (std::size_t a = 0; a < n; ++a)
    for (std::size_t b = a + 1; b < n; ++b)
      if (uniform(rng) < p) g.add_edge(a, b);
  return g;
}

// Size of the largest clique by enumerating every subset (the independent reference; n <= 16).
std::size_t brute_force_clique_size(const UndirectedGraph& g) {
  const std::size_t n = g.size();
  std::size_t best = 0;
  for (std::uint32_t mask = 0; mask < (1u << n); ++mask) {
    std::vector<std::size_t> nodes;
    for (std::size_t v = 0; v < n; ++v)
      if (mask >> v & 1u) nodes.push_back(v);
    if (nodes.size() > best && is_clique(g, nodes)) best = nodes.size();
  }
  return best;
}

TEST(MaxClique, DefaultOptionsValidate) { EXPECT_FALSE(MaxCliqueOptions{}.check().has_value()); }

TEST(MaxClique, InvalidMethodIsAUsageError) {
  MaxCliqueOptions options;
  options.method = static_cast<CliqueMethod>(7);
  ASSERT_TRUE(options.check().has_value());
  EXPECT_NE(options.check()->find("clique.method = 7"), std::string::npos);
  EXPECT_THROW(maximum_clique(UndirectedGraph(3), options), core::UsageError);
}

TEST(MaxClique, EmptyAndEdgelessGraphs) {
  EXPECT_TRUE(maximum_clique(UndirectedGraph(0)).members.empty());
  // With no edges every single node is a maximum clique.
  const CliqueResult r = maximum_clique(UndirectedGraph(5));
  EXPECT_EQ(r.members.size(), 1u);
  EXPECT_TRUE(r.exact);
}

TEST(MaxClique, CompleteGraphIsItsOwnMaximumClique) {
  for (std::size_t n : {1u, 2u, 7u, 64u, 65u, 130u}) {  // word boundaries of the bitsets
    UndirectedGraph g(n);
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) g.add_edge(a, b);
    const CliqueResult r = maximum_clique(g);
    std::vector<std::size_t> all(n);
    std::iota(all.begin(), all.end(), std::size_t{0});
    EXPECT_EQ(r.members, all) << "K" << n;
    EXPECT_TRUE(r.exact);
  }
}

TEST(MaxClique, DisjointCliquesGiveTheLargest) {
  // Cliques on {0..2}, {3..7}, {8..14} plus a path joining them: the answer is {8..14} by construction.
  UndirectedGraph g(15);
  auto clique = [&](std::size_t first, std::size_t last) {
    for (std::size_t a = first; a <= last; ++a)
      for (std::size_t b = a + 1; b <= last; ++b) g.add_edge(a, b);
  };
  clique(0, 2);
  clique(3, 7);
  clique(8, 14);
  g.add_edge(2, 3);
  g.add_edge(7, 8);
  for (CliqueMethod method : {CliqueMethod::kExact, CliqueMethod::kHeuristic}) {
    MaxCliqueOptions options;
    options.method = method;
    const CliqueResult r = maximum_clique(g, options);
    EXPECT_EQ(r.members, (std::vector<std::size_t>{8, 9, 10, 11, 12, 13, 14}));
  }
}

TEST(MaxClique, FindsAPlantedClique) {
  // G(300, 0.1) has cliques of about 4-5 nodes; a planted 25-clique is the unique maximum.
  std::mt19937_64 rng(42);
  UndirectedGraph g = random_graph(300, 0.1, rng);
  std::vector<std::size_t> planted;
  for (std::size_t v = 7; v < 300 && planted.size() < 25; v += 11) planted.push_back(v);
  for (std::size_t a : planted)
    for (std::size_t b : planted) g.add_edge(a, b);
  const CliqueResult r = maximum_clique(g);
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.method_used, CliqueMethod::kExact);
  EXPECT_EQ(r.members, planted);
}

TEST(MaxClique, ExactMatchesBruteForceOn200RandomGraphs) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 200; ++trial) {
    const std::size_t n = 1 + rng() % 14;
    const double p = 0.2 + 0.7 * uniform(rng);
    const UndirectedGraph g = random_graph(n, p, rng);
    const CliqueResult r = maximum_clique(g);
    ASSERT_TRUE(is_clique(g, r.members)) << "trial " << trial;
    ASSERT_EQ(r.members.size(), brute_force_clique_size(g)) << "trial " << trial << " n " << n << " p " << p;
    ASSERT_TRUE(r.exact);
    // The heuristic gives a clique no larger than the maximum.
    MaxCliqueOptions heuristic;
    heuristic.method = CliqueMethod::kHeuristic;
    const CliqueResult h = maximum_clique(g, heuristic);
    ASSERT_TRUE(is_clique(g, h.members));
    ASSERT_LE(h.members.size(), r.members.size());
    ASSERT_FALSE(h.exact);
    ASSERT_EQ(h.method_used, CliqueMethod::kHeuristic);
  }
}

TEST(MaxClique, WorkLimitFallsBackToBestFound) {
  // A dense random graph cannot be settled in one expansion: the result is flagged as not exact and is
  // still a clique no larger than the proven maximum.
  std::mt19937_64 rng(3);
  const UndirectedGraph g = random_graph(80, 0.5, rng);
  MaxCliqueOptions limited;
  limited.max_expansions = 1;
  const CliqueResult cut = maximum_clique(g, limited);
  EXPECT_FALSE(cut.exact);
  EXPECT_EQ(cut.method_used, CliqueMethod::kHeuristic);
  EXPECT_TRUE(is_clique(g, cut.members));
  MaxCliqueOptions unlimited;
  unlimited.max_expansions = 0;
  const CliqueResult full = maximum_clique(g, unlimited);
  EXPECT_TRUE(full.exact);
  EXPECT_TRUE(is_clique(g, full.members));
  EXPECT_GE(full.members.size(), cut.members.size());
  EXPECT_GT(full.expansions, 1u);
}

}  // namespace
}  // namespace auvkit::posegraph
