// Optimal one-to-one assignment (Hungarian / Kuhn-Munkres) and its greedy approximation, used to match
// detections to truth, estimates to truth objects (OSPA, GOSPA, CLEAR MOT).
//
// Problem: rows i = 0..n-1, columns j = 0..m-1, cost C(i, j); an entry of kForbidden (+inf, or NaN) may
// not be used. A matching M is a set of (i, j) pairs using each row and each column at most once and no
// forbidden entry. solve_assignment returns
//   kHungarian: among the matchings of maximum cardinality, one of minimum total cost sum_{(i,j) in M} C(i,j)
//   kGreedy:    repeatedly the cheapest remaining allowed entry whose row and column are both free
//               (ties broken by row, then column), until none is left
// Greedy is what many detection benchmarks use; it is neither maximum nor minimum-cost in general.
//
// Hungarian method: Kuhn (1955), Munkres (1957); this is the O(n^2 m) shortest-augmenting-path form with
// row and column potentials (Jonker & Volgenant 1987; e-maxx "Hungarian algorithm"). Forbidden entries are
// replaced by a big cost B = (2 min(n,m) + 1) max|C_allowed| + 1: any full assignment with one more allowed
// pair is then cheaper than any with one fewer, so the optimum has maximum cardinality, and among those,
// minimum cost; pairs at cost B are dropped from the answer.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace auvkit::eval {

inline constexpr double kForbidden = std::numeric_limits<double>::infinity();
inline constexpr int kUnassigned = -1;

enum class AssignmentMethod { kHungarian, kGreedy };
// "hungarian", "greedy".
std::string to_string(AssignmentMethod method);
// Throws core::UsageError naming the value and the choices.
AssignmentMethod parse_assignment_method(std::string_view text);

struct Assignment {
  std::vector<int> col_of_row;  // kUnassigned when the row has no partner
  std::vector<int> row_of_col;
  std::size_t matches = 0;
  double total_cost = 0.0;  // sum of the costs of the matched pairs
};

// Dense cost matrix (n x m, any shape, empty allowed).
Assignment solve_assignment(const Eigen::MatrixXd& cost,
                            AssignmentMethod method = AssignmentMethod::kHungarian);

// An allowed pair of a sparse problem; every pair not listed is forbidden. At most one edge per (row, col).
struct AssignmentEdge {
  int row = 0;
  int col = 0;
  double cost = 0.0;
};

// The same problem given by its allowed pairs. The bipartite graph of allowed pairs is split into connected
// components and each is solved densely, which gives the same answer as solve_assignment on the full matrix
// (forbidden entries decouple the components) at the cost of the largest component: matching thousands of
// detections against truth objects with a small radius stays fast.
Assignment solve_sparse_assignment(int rows, int cols, std::span<const AssignmentEdge> edges,
                                   AssignmentMethod method = AssignmentMethod::kHungarian);

}  // namespace auvkit::eval
