// Maximum clique of an undirected graph: the selection step of pairwise consistency maximisation (PCM,
// posegraph/pcm.h), where nodes are loop closures and edges join pairs that agree with each other.
//
// Exact mode is branch and bound with a greedy-colouring bound on bitsets (Tomita and Seki's MCQ as
// recast on bitsets by San Segundo's BBMC), started from the heuristic's clique as the incumbent and on
// the k-core that can still hold a larger clique. Heuristic mode is Pattabiraman et al.'s greedy search
// (2015): from every vertex, repeatedly add the highest-degree candidate adjacent to all members.
// The exact search has a work limit (branch-and-bound expansions, not time, so results are reproducible);
// when it is hit the best clique found so far is returned with exact = false.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace auvkit::posegraph {

// A simple undirected graph on nodes 0..n-1, stored as one adjacency bitset per node.
class UndirectedGraph {
 public:
  explicit UndirectedGraph(std::size_t node_count = 0);

  std::size_t size() const { return node_count_; }
  // Adds the edge {a, b}; self-loops are ignored. Both must be < size().
  void add_edge(std::size_t a, std::size_t b);
  bool has_edge(std::size_t a, std::size_t b) const;
  std::size_t degree(std::size_t a) const;
  std::size_t edge_count() const;
  // Words of node a's adjacency bitset (bit b of word b / 64).
  const std::uint64_t* row(std::size_t a) const { return bits_.data() + a * words_; }
  std::size_t words() const { return words_; }

 private:
  std::size_t node_count_ = 0;
  std::size_t words_ = 0;
  std::vector<std::uint64_t> bits_;
};

enum class CliqueMethod {
  kExact,      // branch and bound (falls back to the best found when max_expansions is reached)
  kHeuristic,  // greedy only: fast, a maximal clique that is usually but not always maximum
};

struct MaxCliqueOptions {
  // kExact or kHeuristic. Default kExact.
  CliqueMethod method = CliqueMethod::kExact;
  // Work limit of the exact search, in branch-and-bound expansions (one colouring of a candidate set
  // each); 0 means no limit. Default 2,000,000 (about a second on the PCM graphs of docs/slam/outliers.md).
  std::uint64_t max_expansions = 2'000'000;

  // nullopt when valid, else a message naming the field, the value and the rule.
  std::optional<std::string> check() const;
};

struct CliqueResult {
  std::vector<std::size_t> members;                 // node indices, ascending
  bool exact = false;                               // members is proven to be a maximum clique
  CliqueMethod method_used = CliqueMethod::kExact;  // kHeuristic when asked for, or when the limit was hit
  std::uint64_t expansions = 0;                     // branch-and-bound expansions spent (0 in heuristic mode)
};

// The maximum clique (or the heuristic's) of g. Throws core::UsageError when options.check() fails.
CliqueResult maximum_clique(const UndirectedGraph& g, const MaxCliqueOptions& options = {});

// Whether every pair of distinct nodes in nodes is joined by an edge (for tests and assertions).
bool is_clique(const UndirectedGraph& g, const std::vector<std::size_t>& nodes);

}  // namespace auvkit::posegraph
