#include "eval/assignment.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/error.h"

namespace auvkit::eval {
namespace {

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

// Brute force over every injection of rows into columns (rows <= cols) or of columns into rows: the best
// (most allowed pairs, then least cost) set of allowed pairs contained in one of them. Any matching is
// contained in some full injection, and the optimum's injection keeps exactly its pairs allowed, so this
// is the optimum.
struct Brute {
  std::size_t matches = 0;
  double cost = 0.0;
};
Brute brute_force(const Eigen::MatrixXd& C) {
  const bool transposed = C.rows() > C.cols();
  const Eigen::MatrixXd M = transposed ? Eigen::MatrixXd(C.transpose()) : C;
  const int n = static_cast<int>(M.rows()), m = static_cast<int>(M.cols());
  std::vector<int> cols(static_cast<std::size_t>(m));
  std::iota(cols.begin(), cols.end(), 0);
  Brute best{0, std::numeric_limits<double>::infinity()};
  // Permutations of all columns; the first n are the rows' partners (repeats are harmless).
  do {
    Brute b;
    for (int i = 0; i < n; ++i) {
      const double c = M(i, cols[static_cast<std::size_t>(i)]);
      if (std::isfinite(c)) {
        ++b.matches;
        b.cost += c;
      }
    }
    if (b.matches > best.matches || (b.matches == best.matches && b.cost < best.cost)) best = b;
  } while (std::next_permutation(cols.begin(), cols.end()));
  if (best.matches == 0) best.cost = 0.0;
  return best;
}

void expect_consistent(const Assignment& a, const Eigen::MatrixXd& C) {
  std::size_t matches = 0;
  double cost = 0.0;
  for (int i = 0; i < C.rows(); ++i) {
    const int j = a.col_of_row[static_cast<std::size_t>(i)];
    if (j == kUnassigned) continue;
    ASSERT_EQ(a.row_of_col[static_cast<std::size_t>(j)], i);
    ASSERT_TRUE(std::isfinite(C(i, j))) << "forbidden pair used: " << i << ", " << j;
    ++matches;
    cost += C(i, j);
  }
  EXPECT_EQ(matches, a.matches);
  EXPECT_NEAR(cost, a.total_cost, 1e-9);
}

TEST(Hungarian, SolvesAThreeByThreeByHand) {
  Eigen::MatrixXd C(3, 3);
  C << 4, 1, 3,  //
      2, 0, 5,   //
      3, 2, 2;
  // The 6 permutations cost: (0,1,2) 4+0+2 = 6, (0,2,1) 4+5+2 = 11, (1,0,2) 1+2+2 = 5,
  // (1,2,0) 1+5+3 = 9, (2,0,1) 3+2+2 = 7, (2,1,0) 3+0+3 = 6: the optimum is 5, rows -> columns 1, 0, 2.
  const Assignment a = solve_assignment(C);
  EXPECT_EQ(a.col_of_row, (std::vector<int>{1, 0, 2}));
  EXPECT_DOUBLE_EQ(a.total_cost, 5.0);
  EXPECT_EQ(a.matches, 3u);
}

TEST(Hungarian, MatchesBruteForceOnRandomSixBySixMatrices) {
  std::mt19937_64 rng(20240601);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::MatrixXd C(6, 6);
    for (Eigen::Index k = 0; k < C.size(); ++k) C.data()[k] = 100.0 * uniform(rng);
    const Assignment a = solve_assignment(C);
    const Brute b = brute_force(C);
    expect_consistent(a, C);
    EXPECT_EQ(a.matches, 6u);
    EXPECT_NEAR(a.total_cost, b.cost, 1e-9) << "trial " << trial << "\n" << C;
  }
}

TEST(Hungarian, MatchesBruteForceOnRectangularMatrices) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 100; ++trial) {
    const int rows = trial % 2 == 0 ? 4 : 6, cols = trial % 2 == 0 ? 6 : 4;
    Eigen::MatrixXd C(rows, cols);
    for (Eigen::Index k = 0; k < C.size(); ++k) C.data()[k] = uniform(rng);
    const Assignment a = solve_assignment(C);
    expect_consistent(a, C);
    EXPECT_EQ(a.matches, 4u);
    EXPECT_NEAR(a.total_cost, brute_force(C).cost, 1e-12) << "trial " << trial;
  }
}

TEST(Hungarian, MaximisesMatchesThenMinimisesCostWithForbiddenPairs) {
  std::mt19937_64 rng(99);
  for (int trial = 0; trial < 200; ++trial) {
    Eigen::MatrixXd C(6, 6);
    for (Eigen::Index k = 0; k < C.size(); ++k) {
      C.data()[k] = uniform(rng) < 0.6 ? kForbidden : 10.0 * uniform(rng);
    }
    const Assignment a = solve_assignment(C);
    const Brute b = brute_force(C);
    expect_consistent(a, C);
    EXPECT_EQ(a.matches, b.matches) << "trial " << trial << "\n" << C;
    EXPECT_NEAR(a.total_cost, b.cost, 1e-9) << "trial " << trial << "\n" << C;
  }
}

TEST(Greedy, TakesTheCheapestPairFirstEvenWhenThatCostsAMatch) {
  // Greedy takes (0, 0) = 1 first; row 1 then has only the forbidden column 1 left: one match.
  // Hungarian pairs (0, 1) + (1, 0) = 2 + 2: two matches.
  Eigen::MatrixXd C(2, 2);
  C << 1, 2,  //
      2, kForbidden;
  const Assignment g = solve_assignment(C, AssignmentMethod::kGreedy);
  EXPECT_EQ(g.matches, 1u);
  EXPECT_EQ(g.col_of_row[0], 0);
  const Assignment h = solve_assignment(C, AssignmentMethod::kHungarian);
  EXPECT_EQ(h.matches, 2u);
  EXPECT_DOUBLE_EQ(h.total_cost, 4.0);
  // Without forbidden pairs greedy is merely more expensive: 1 + 100 against 2 + 2.
  C(1, 1) = 100;
  EXPECT_DOUBLE_EQ(solve_assignment(C, AssignmentMethod::kGreedy).total_cost, 101.0);
  EXPECT_DOUBLE_EQ(solve_assignment(C).total_cost, 4.0);
}

TEST(SparseAssignment, EqualsTheDenseSolutionComponentByComponent) {
  std::mt19937_64 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const int rows = 30, cols = 40;
    Eigen::MatrixXd C = Eigen::MatrixXd::Constant(rows, cols, kForbidden);
    std::vector<AssignmentEdge> edges;
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) {
        if (uniform(rng) < 0.08) {
          C(i, j) = uniform(rng);
          edges.push_back({i, j, C(i, j)});
        }
      }
    }
    for (AssignmentMethod method : {AssignmentMethod::kHungarian, AssignmentMethod::kGreedy}) {
      const Assignment dense = solve_assignment(C, method);
      const Assignment sparse = solve_sparse_assignment(rows, cols, edges, method);
      expect_consistent(sparse, C);
      EXPECT_EQ(sparse.matches, dense.matches) << to_string(method) << " trial " << trial;
      EXPECT_NEAR(sparse.total_cost, dense.total_cost, 1e-9) << to_string(method) << " trial " << trial;
    }
  }
}

TEST(Assignment, HandlesEmptyAndAllForbiddenMatrices) {
  const Assignment empty = solve_assignment(Eigen::MatrixXd(0, 3));
  EXPECT_EQ(empty.matches, 0u);
  EXPECT_EQ(empty.row_of_col, (std::vector<int>{kUnassigned, kUnassigned, kUnassigned}));
  const Assignment none = solve_assignment(Eigen::MatrixXd::Constant(2, 2, kForbidden));
  EXPECT_EQ(none.matches, 0u);
  EXPECT_EQ(none.col_of_row, (std::vector<int>{kUnassigned, kUnassigned}));
}

TEST(Assignment, ParsesMethodNamesAndRejectsOthers) {
  EXPECT_EQ(parse_assignment_method("hungarian"), AssignmentMethod::kHungarian);
  EXPECT_EQ(parse_assignment_method(to_string(AssignmentMethod::kGreedy)), AssignmentMethod::kGreedy);
  EXPECT_THROW(parse_assignment_method("auction"), core::UsageError);
}

}  // namespace
}  // namespace auvkit::eval
