#include "posegraph/max_clique.h"

#include <algorithm>
#include <bit>
#include <numeric>

#include "core/error.h"

namespace auvkit::posegraph {

UndirectedGraph::UndirectedGraph(std::size_t node_count)
    : node_count_(node_count), words_((node_count + 63) / 64), bits_(node_count * words_, 0) {}

void UndirectedGraph::add_edge(std::size_t a, std::size_t b) {
  if (a == b) return;
  bits_[a * words_ + b / 64] |= std::uint64_t{1} << (b % 64);
  bits_[b * words_ + a / 64] |= std::uint64_t{1} << (a % 64);
}

bool UndirectedGraph::has_edge(std::size_t a, std::size_t b) const {
  return (bits_[a * words_ + b / 64] >> (b % 64)) & 1u;
}

std::size_t UndirectedGraph::degree(std::size_t a) const {
  std::size_t d = 0;
  for (std::size_t w = 0; w < words_; ++w) d += static_cast<std::size_t>(std::popcount(row(a)[w]));
  return d;
}

std::size_t UndirectedGraph::edge_count() const {
  std::size_t twice = 0;
  for (std::size_t a = 0; a < node_count_; ++a) twice += degree(a);
  return twice / 2;
}

bool is_clique(const UndirectedGraph& g, const std::vector<std::size_t>& nodes) {
  for (std::size_t i = 0; i < nodes.size(); ++i)
    for (std::size_t j = i + 1; j < nodes.size(); ++j)
      if (nodes[i] == nodes[j] || !g.has_edge(nodes[i], nodes[j])) return false;
  return true;
}

std::optional<std::string> MaxCliqueOptions::check() const {
  if (method != CliqueMethod::kExact && method != CliqueMethod::kHeuristic)
    return "clique.method = " + std::to_string(static_cast<int>(method)) + ", must be exact or heuristic";
  return std::nullopt;
}

namespace {

using Bits = std::vector<std::uint64_t>;

bool empty(const Bits& b) {
  return std::all_of(b.begin(), b.end(), [](std::uint64_t w) { return w == 0; });
}
std::size_t count(const Bits& b) {
  std::size_t n = 0;
  for (std::uint64_t w : b) n += static_cast<std::size_t>(std::popcount(w));
  return n;
}
// Lowest set bit; the caller checks that b is not empty.
std::size_t lowest(const Bits& b) {
  for (std::size_t w = 0;; ++w)
    if (b[w]) return w * 64 + static_cast<std::size_t>(std::countr_zero(b[w]));
}
void clear_bit(Bits& b, std::size_t i) { b[i / 64] &= ~(std::uint64_t{1} << (i % 64)); }

// The search runs on a relabelled copy in which node 0 has the highest degree: the greedy steps then take
// the lowest set bit, and the colouring visits vertices in degree order (a good order for MCQ).
class Search {
 public:
  Search(const UndirectedGraph& g, std::uint64_t max_expansions) : max_expansions_(max_expansions) {
    const std::size_t n = g.size();
    words_ = (n + 63) / 64;
    degree_.resize(n);
    for (std::size_t v = 0; v < n; ++v) degree_[v] = g.degree(v);
    label_.resize(n);
    std::iota(label_.begin(), label_.end(), std::size_t{0});
    std::stable_sort(label_.begin(), label_.end(),
                     [&](std::size_t a, std::size_t b) { return degree_[a] > degree_[b]; });
    std::vector<std::size_t> position(n);
    for (std::size_t i = 0; i < n; ++i) position[label_[i]] = i;
    adjacency_.assign(n, Bits(words_, 0));
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t j = 0; j < n; ++j)
        if (g.has_edge(label_[i], label_[j])) adjacency_[i][j / 64] |= std::uint64_t{1} << (j % 64);
    std::sort(degree_.begin(), degree_.end(), std::greater<>());
  }

  // Pattabiraman's greedy clique from every seed whose degree could still beat the incumbent.
  void greedy() {
    const std::size_t n = adjacency_.size();
    for (std::size_t seed = 0; seed < n; ++seed) {
      if (degree_[seed] + 1 <= best_.size()) break;  // degrees descend: no later seed can do better
      std::vector<std::size_t> clique{seed};
      Bits candidates = adjacency_[seed];
      while (!empty(candidates)) {
        if (clique.size() + count(candidates) <= best_.size()) break;
        const std::size_t u = lowest(candidates);
        clique.push_back(u);
        for (std::size_t w = 0; w < words_; ++w) candidates[w] &= adjacency_[u][w];
      }
      if (clique.size() > best_.size()) best_ = std::move(clique);
    }
  }

  // Branch and bound from the incumbent; returns whether it finished within the work limit.
  bool exact() {
    const std::size_t n = adjacency_.size();
    Bits candidates(words_, 0);
    for (std::size_t v = 0; v < n; ++v) candidates[v / 64] |= std::uint64_t{1} << (v % 64);
    prune_to_core(candidates);
    std::vector<std::size_t> clique;
    expand(clique, std::move(candidates));
    return !aborted_;
  }

  std::vector<std::size_t> best_members() const {
    std::vector<std::size_t> out;
    for (std::size_t v : best_) out.push_back(label_[v]);
    std::sort(out.begin(), out.end());
    return out;
  }
  std::uint64_t expansions() const { return expansions_; }

 private:
  // A vertex with fewer than |best| neighbours among the remaining ones lies in no clique larger than
  // the incumbent; peel such vertices until none is left (the |best|-core).
  void prune_to_core(Bits& alive) {
    bool changed = true;
    while (changed) {
      changed = false;
      for (std::size_t v = 0; v < adjacency_.size(); ++v) {
        if (!((alive[v / 64] >> (v % 64)) & 1u)) continue;
        std::size_t d = 0;
        for (std::size_t w = 0; w < words_; ++w)
          d += static_cast<std::size_t>(std::popcount(alive[w] & adjacency_[v][w]));
        if (d < best_.size()) {
          clear_bit(alive, v);
          changed = true;
        }
      }
    }
  }

  // MCQ step: colour the candidates greedily (colour classes are independent sets, so a clique takes at
  // most one vertex per colour), then branch on vertices from the highest colour down, stopping as soon
  // as |clique| + colour cannot beat the incumbent.
  void expand(std::vector<std::size_t>& clique, Bits candidates) {
    if (max_expansions_ != 0 && expansions_ >= max_expansions_) {
      aborted_ = true;
      return;
    }
    ++expansions_;
    std::vector<std::size_t> order;
    std::vector<std::size_t> colour;
    Bits uncoloured = candidates;
    for (std::size_t k = 1; !empty(uncoloured); ++k) {
      Bits independent = uncoloured;
      while (!empty(independent)) {
        const std::size_t v = lowest(independent);
        clear_bit(uncoloured, v);
        clear_bit(independent, v);
        for (std::size_t w = 0; w < words_; ++w) independent[w] &= ~adjacency_[v][w];
        order.push_back(v);
        colour.push_back(k);
      }
    }
    for (std::size_t i = order.size(); i-- > 0;) {
      if (clique.size() + colour[i] <= best_.size()) return;
      const std::size_t v = order[i];
      clique.push_back(v);
      Bits next(words_);
      for (std::size_t w = 0; w < words_; ++w) next[w] = candidates[w] & adjacency_[v][w];
      if (empty(next)) {
        if (clique.size() > best_.size()) best_ = clique;
      } else {
        expand(clique, std::move(next));
      }
      clique.pop_back();
      if (aborted_) return;
      clear_bit(candidates, v);
    }
  }

  std::uint64_t max_expansions_;
  std::size_t words_ = 0;
  std::vector<std::size_t> degree_;  // by new label, descending
  std::vector<std::size_t> label_;   // new label -> original node
  std::vector<Bits> adjacency_;      // by new label
  std::vector<std::size_t> best_;    // new labels
  std::uint64_t expansions_ = 0;
  bool aborted_ = false;
};

}  // namespace

CliqueResult maximum_clique(const UndirectedGraph& g, const MaxCliqueOptions& options) {
  if (auto problem = options.check()) throw core::UsageError("max_clique: " + *problem);
  CliqueResult result;
  if (g.size() == 0) {
    result.exact = true;
    return result;
  }
  Search search(g, options.max_expansions);
  search.greedy();
  if (options.method == CliqueMethod::kExact) {
    result.exact = search.exact();
    result.method_used = result.exact ? CliqueMethod::kExact : CliqueMethod::kHeuristic;
  } else {
    result.method_used = CliqueMethod::kHeuristic;
  }
  result.members = search.best_members();
  result.expansions = search.expansions();
  return result;
}

}  // namespace auvkit::posegraph
