#include "eval/assignment.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <numeric>
#include <tuple>

#include "core/error.h"

namespace auvkit::eval {

namespace {

bool allowed(double c) { return std::isfinite(c); }

Assignment empty_assignment(int rows, int cols) {
  Assignment a;
  a.col_of_row.assign(static_cast<std::size_t>(rows), kUnassigned);
  a.row_of_col.assign(static_cast<std::size_t>(cols), kUnassigned);
  return a;
}

// Minimum-cost assignment of every row of an n x m matrix (n <= m, all entries finite) to distinct columns.
// Returns col_of_row. Shortest augmenting paths with potentials u (rows) and v (columns): after each phase
// u_i + v_j <= C(i, j) for all (i, j), with equality on the matched pairs (complementary slackness), so
// the final assignment is optimal. Indices are 1-based inside, column 0 is the virtual start.
std::vector<int> hungarian_rows(const Eigen::MatrixXd& C) {
  const int n = static_cast<int>(C.rows());
  const int m = static_cast<int>(C.cols());
  assert(n <= m);
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(static_cast<std::size_t>(n) + 1, 0.0), v(static_cast<std::size_t>(m) + 1, 0.0);
  std::vector<int> p(static_cast<std::size_t>(m) + 1, 0);    // p[j]: row matched to column j (0 = none)
  std::vector<int> way(static_cast<std::size_t>(m) + 1, 0);  // previous column on the augmenting path
  std::vector<double> minv(static_cast<std::size_t>(m) + 1);
  std::vector<char> used(static_cast<std::size_t>(m) + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        // Reduced cost of extending the alternating tree from row i0 to column j.
        const double cur = C(i0 - 1, j - 1) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    // Flip the augmenting path back to the start.
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> col_of_row(static_cast<std::size_t>(n), kUnassigned);
  for (int j = 1; j <= m; ++j) {
    if (p[j] != 0) col_of_row[p[j] - 1] = j - 1;
  }
  return col_of_row;
}

Assignment hungarian(const Eigen::MatrixXd& cost) {
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  Assignment a = empty_assignment(rows, cols);
  if (rows == 0 || cols == 0) return a;
  // Rows must not outnumber columns: solve the transpose when they do.
  const bool transposed = rows > cols;
  Eigen::MatrixXd C = transposed ? Eigen::MatrixXd(cost.transpose()) : cost;
  double max_abs = 0.0;
  bool any_allowed = false;
  for (Eigen::Index k = 0; k < C.size(); ++k) {
    if (allowed(C.data()[k])) {
      max_abs = std::max(max_abs, std::abs(C.data()[k]));
      any_allowed = true;
    }
  }
  if (!any_allowed) return a;
  const double big = (2.0 * static_cast<double>(C.rows()) + 1.0) * max_abs + 1.0;
  for (Eigen::Index k = 0; k < C.size(); ++k) {
    if (!allowed(C.data()[k])) C.data()[k] = big;
  }
  const std::vector<int> col_of_row = hungarian_rows(C);
  for (int r = 0; r < static_cast<int>(col_of_row.size()); ++r) {
    const int c = col_of_row[r];
    const int i = transposed ? c : r, j = transposed ? r : c;
    if (c == kUnassigned || !allowed(cost(i, j))) continue;
    a.col_of_row[i] = j;
    a.row_of_col[j] = i;
    ++a.matches;
    a.total_cost += cost(i, j);
  }
  return a;
}

Assignment greedy_from_edges(int rows, int cols, std::vector<AssignmentEdge> edges) {
  Assignment a = empty_assignment(rows, cols);
  std::sort(edges.begin(), edges.end(), [](const AssignmentEdge& x, const AssignmentEdge& y) {
    return std::tie(x.cost, x.row, x.col) < std::tie(y.cost, y.row, y.col);
  });
  for (const AssignmentEdge& e : edges) {
    if (a.col_of_row[e.row] != kUnassigned || a.row_of_col[e.col] != kUnassigned) continue;
    a.col_of_row[e.row] = e.col;
    a.row_of_col[e.col] = e.row;
    ++a.matches;
    a.total_cost += e.cost;
  }
  return a;
}

int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return x;
}

}  // namespace

std::string to_string(AssignmentMethod method) {
  return method == AssignmentMethod::kHungarian ? "hungarian" : "greedy";
}

AssignmentMethod parse_assignment_method(std::string_view text) {
  if (text == "hungarian") return AssignmentMethod::kHungarian;
  if (text == "greedy") return AssignmentMethod::kGreedy;
  throw core::UsageError("eval: assignment method '" + std::string(text) + "', must be hungarian or greedy");
}

Assignment solve_assignment(const Eigen::MatrixXd& cost, AssignmentMethod method) {
  if (method == AssignmentMethod::kHungarian) return hungarian(cost);
  std::vector<AssignmentEdge> edges;
  for (int i = 0; i < cost.rows(); ++i) {
    for (int j = 0; j < cost.cols(); ++j) {
      if (allowed(cost(i, j))) edges.push_back({i, j, cost(i, j)});
    }
  }
  return greedy_from_edges(static_cast<int>(cost.rows()), static_cast<int>(cost.cols()), std::move(edges));
}

Assignment solve_sparse_assignment(int rows, int cols, std::span<const AssignmentEdge> edges,
                                   AssignmentMethod method) {
  std::vector<AssignmentEdge> kept;
  kept.reserve(edges.size());
  for (const AssignmentEdge& e : edges) {
    assert(e.row >= 0 && e.row < rows && e.col >= 0 && e.col < cols);
    if (allowed(e.cost)) kept.push_back(e);
  }
  if (method == AssignmentMethod::kGreedy) return greedy_from_edges(rows, cols, std::move(kept));

  Assignment a = empty_assignment(rows, cols);
  // Connected components of the bipartite graph: nodes 0..rows-1 are rows, rows..rows+cols-1 columns.
  std::vector<int> parent(static_cast<std::size_t>(rows + cols));
  std::iota(parent.begin(), parent.end(), 0);
  for (const AssignmentEdge& e : kept) {
    const int ra = find_root(parent, e.row), rb = find_root(parent, rows + e.col);
    if (ra != rb) parent[ra] = rb;
  }
  // Group edges by component, and give each row and column a local index within its component.
  std::vector<int> component(static_cast<std::size_t>(rows + cols), -1);
  std::vector<std::vector<int>> comp_rows, comp_cols;
  std::vector<std::vector<AssignmentEdge>> comp_edges;
  std::vector<int> local(static_cast<std::size_t>(rows + cols), -1);
  auto component_of = [&](int node) {
    const int root = find_root(parent, node);
    if (component[root] < 0) {
      component[root] = static_cast<int>(comp_edges.size());
      comp_rows.emplace_back();
      comp_cols.emplace_back();
      comp_edges.emplace_back();
    }
    return component[root];
  };
  for (const AssignmentEdge& e : kept) {
    const int k = component_of(e.row);
    if (local[e.row] < 0) {
      local[e.row] = static_cast<int>(comp_rows[k].size());
      comp_rows[k].push_back(e.row);
    }
    if (local[rows + e.col] < 0) {
      local[rows + e.col] = static_cast<int>(comp_cols[k].size());
      comp_cols[k].push_back(e.col);
    }
    comp_edges[k].push_back(e);
  }
  for (std::size_t k = 0; k < comp_edges.size(); ++k) {
    Eigen::MatrixXd C = Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(comp_rows[k].size()),
                                                  static_cast<Eigen::Index>(comp_cols[k].size()), kForbidden);
    for (const AssignmentEdge& e : comp_edges[k]) C(local[e.row], local[rows + e.col]) = e.cost;
    const Assignment sub = hungarian(C);
    for (std::size_t li = 0; li < sub.col_of_row.size(); ++li) {
      const int lj = sub.col_of_row[li];
      if (lj == kUnassigned) continue;
      const int i = comp_rows[k][li], j = comp_cols[k][static_cast<std::size_t>(lj)];
      a.col_of_row[i] = j;
      a.row_of_col[j] = i;
      ++a.matches;
      a.total_cost += C(static_cast<Eigen::Index>(li), lj);
    }
  }
  return a;
}

}  // namespace auvkit::eval
