#include "eval/mesh_tree.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <numeric>
#include <thread>

namespace auvkit::eval {

namespace {

// The query stack holds at most one pending sibling per level plus the node being expanded.
constexpr int kMaxDepthLimit = 64;

double box_distance_squared(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  // Per axis: how far p lies outside [lo, hi] (0 inside).
  const Eigen::Vector3d d = (lo - p).cwiseMax(p - hi).cwiseMax(0.0);
  return d.squaredNorm();
}

// The bits of a 21-bit integer spread to every third bit (for a 63-bit Morton code).
uint64_t spread_bits(uint64_t x) {
  x &= 0x1fffff;
  x = (x | x << 32) & 0x1f00000000ffffull;
  x = (x | x << 16) & 0x1f0000ff0000ffull;
  x = (x | x << 8) & 0x100f00f00f00f00full;
  x = (x | x << 4) & 0x10c30c30c30c30c3ull;
  x = (x | x << 2) & 0x1249249249249249ull;
  return x;
}

}  // namespace

MeshTree::MeshTree(const TriangleMesh& mesh, int max_depth, int leaf_size)
    : max_depth_(std::clamp(max_depth, 0, kMaxDepthLimit)), leaf_size_(std::max(1, leaf_size)) {
  const std::size_t n = mesh.triangles.size();
  a_.resize(n);
  b_.resize(n);
  c_.resize(n);
  std::vector<Eigen::Vector3d> centroids(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& t = mesh.triangles[i];
    assert(t[0] < mesh.vertices_m.size() && t[1] < mesh.vertices_m.size() && t[2] < mesh.vertices_m.size());
    a_[i] = mesh.vertices_m[t[0]];
    b_[i] = mesh.vertices_m[t[1]];
    c_[i] = mesh.vertices_m[t[2]];
    centroids[i] = (a_[i] + b_[i] + c_[i]) / 3.0;
  }
  tri_index_.resize(n);
  std::iota(tri_index_.begin(), tri_index_.end(), 0u);
  if (n == 0) return;
  nodes_.reserve(2 * (n / static_cast<std::size_t>(leaf_size_)) + 1);
  build(0, static_cast<uint32_t>(n), 0, centroids);
  // Store the corners in tree order so that a leaf's triangles are contiguous in memory.
  std::vector<Eigen::Vector3d> a(n), b(n), c(n);
  for (std::size_t k = 0; k < n; ++k) {
    a[k] = a_[tri_index_[k]];
    b[k] = b_[tri_index_[k]];
    c[k] = c_[tri_index_[k]];
  }
  a_ = std::move(a);
  b_ = std::move(b);
  c_ = std::move(c);
}

int MeshTree::build(uint32_t begin, uint32_t end, int depth, std::vector<Eigen::Vector3d>& centroids) {
  const int index = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Node node;
  node.lo.setConstant(std::numeric_limits<double>::infinity());
  node.hi.setConstant(-std::numeric_limits<double>::infinity());
  Eigen::Vector3d clo = node.lo, chi = node.hi;
  for (uint32_t k = begin; k < end; ++k) {
    const uint32_t t = tri_index_[k];
    node.lo = node.lo.cwiseMin(a_[t]).cwiseMin(b_[t]).cwiseMin(c_[t]);
    node.hi = node.hi.cwiseMax(a_[t]).cwiseMax(b_[t]).cwiseMax(c_[t]);
    clo = clo.cwiseMin(centroids[t]);
    chi = chi.cwiseMax(centroids[t]);
  }
  const uint32_t count = end - begin;
  Eigen::Index axis = 0;
  const double extent = (chi - clo).maxCoeff(&axis);
  depth_ = std::max(depth_, depth);
  if (count <= static_cast<uint32_t>(leaf_size_) || depth >= max_depth_ || !(extent > 0.0)) {
    node.first = begin;
    node.count = count;
    nodes_[static_cast<std::size_t>(index)] = node;
    return index;
  }
  const uint32_t mid = begin + count / 2;
  std::nth_element(
      tri_index_.begin() + begin, tri_index_.begin() + mid, tri_index_.begin() + end,
      [&centroids, axis](uint32_t x, uint32_t y) { return centroids[x][axis] < centroids[y][axis]; });
  nodes_[static_cast<std::size_t>(index)] = node;
  build(begin, mid, depth + 1, centroids);  // the left child is index + 1
  const int right = build(mid, end, depth + 1, centroids);
  nodes_[static_cast<std::size_t>(index)].first = static_cast<uint32_t>(right);
  nodes_[static_cast<std::size_t>(index)].count = 0;
  return index;
}

MeshTree::Nearest MeshTree::nearest(const Eigen::Vector3d& p, double max_distance_m) const {
  Nearest best;
  if (nodes_.empty()) return best;
  double best_d2 = max_distance_m < std::numeric_limits<double>::infinity()
                       ? max_distance_m * max_distance_m
                       : std::numeric_limits<double>::infinity();
  struct Entry {
    uint32_t node;
    double d2;
  };
  std::array<Entry, 2 * kMaxDepthLimit + 4> stack;
  int top = 0;
  bool hit = false;
  stack[top++] = {0, box_distance_squared(p, nodes_[0].lo, nodes_[0].hi)};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.d2 >= best_d2) continue;
    const Node& n = nodes_[e.node];
    if (n.count > 0) {
      for (uint32_t k = n.first; k < n.first + n.count; ++k) {
        const Eigen::Vector3d q = closest_point_on_triangle(p, a_[k], b_[k], c_[k]);
        const double d2 = (p - q).squaredNorm();
        if (d2 < best_d2) {
          best_d2 = d2;
          best.point_m = q;
          best.triangle = tri_index_[k];
          hit = true;
        }
      }
      continue;
    }
    const uint32_t left = e.node + 1, right = n.first;
    const double dl = box_distance_squared(p, nodes_[left].lo, nodes_[left].hi);
    const double dr = box_distance_squared(p, nodes_[right].lo, nodes_[right].hi);
    // Push the farther child first so the nearer one is expanded next.
    const bool left_first = dl <= dr;
    const Entry near_child{left_first ? left : right, left_first ? dl : dr};
    const Entry far_child{left_first ? right : left, left_first ? dr : dl};
    assert(top + 2 <= static_cast<int>(stack.size()));
    if (far_child.d2 < best_d2) stack[top++] = far_child;
    if (near_child.d2 < best_d2) stack[top++] = near_child;
  }
  if (hit) best.distance_m = (p - best.point_m).norm();
  return best;
}

std::vector<MeshTree::Nearest> MeshTree::nearest_batch(std::span<const Eigen::Vector3d> points,
                                                       unsigned threads) const {
  const std::size_t n = points.size();
  std::vector<Nearest> out(n);
  if (n == 0) return out;
  // Morton order of the points over their bounding box, quantised to 2^21 steps per axis.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (const Eigen::Vector3d& p : points) {
    if (!p.allFinite()) continue;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Eigen::Vector3d extent = (hi - lo).cwiseMax(1e-300);
  std::vector<std::pair<uint64_t, uint32_t>> order(n);
  for (std::size_t i = 0; i < n; ++i) {
    uint64_t key = 0;
    if (points[i].allFinite()) {
      const Eigen::Vector3d u =
          ((points[i] - lo).cwiseQuotient(extent) * 2097151.0).cwiseMax(0.0).cwiseMin(2097151.0);
      key = spread_bits(static_cast<uint64_t>(u.x())) | spread_bits(static_cast<uint64_t>(u.y())) << 1 |
            spread_bits(static_cast<uint64_t>(u.z())) << 2;
    }
    order[i] = {key, static_cast<uint32_t>(i)};
  }
  std::sort(order.begin(), order.end());
  if (threads == 0) threads = std::max(1u, std::thread::hardware_concurrency());
  // Below a few thousand queries a thread costs more than it saves.
  threads = static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, n / 4096)));
  auto run = [&](std::size_t begin, std::size_t end) {
    for (std::size_t k = begin; k < end; ++k) out[order[k].second] = nearest(points[order[k].second]);
  };
  if (threads <= 1) {
    run(0, n);
    return out;
  }
  std::vector<std::thread> pool;
  pool.reserve(threads);
  for (unsigned t = 0; t < threads; ++t) pool.emplace_back(run, n * t / threads, n * (t + 1) / threads);
  for (std::thread& t : pool) t.join();
  return out;
}

std::optional<double> ray_triangle_intersection(const Eigen::Vector3d& origin,
                                                const Eigen::Vector3d& direction, const Eigen::Vector3d& a,
                                                const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  const Eigen::Vector3d e1 = b - a, e2 = c - a;
  const Eigen::Vector3d p = direction.cross(e2);
  const double det = e1.dot(p);
  if (det == 0.0 || !std::isfinite(det)) return std::nullopt;
  const double inv_det = 1.0 / det;
  const Eigen::Vector3d s = origin - a;
  const double u = s.dot(p) * inv_det;
  if (!(u >= 0.0 && u <= 1.0)) return std::nullopt;
  const Eigen::Vector3d q = s.cross(e1);
  const double v = direction.dot(q) * inv_det;
  if (!(v >= 0.0 && u + v <= 1.0)) return std::nullopt;
  const double t = e2.dot(q) * inv_det;
  if (!(t >= 0.0)) return std::nullopt;
  return t;
}

namespace {

// Slab test: the ray parameter at which origin + t d enters the box, if it does within [0, t_max].
// inv_d = 1 / d per axis (infinite for a zero component). A zero component with the origin on a slab's
// plane gives 0 * inf = NaN, which the comparisons below ignore: that axis then does not constrain t,
// which is conservative. The small slack keeps rounding from culling a box that a flat triangle
// (zero-thickness box) lies on.
bool ray_enters_box(const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, const Eigen::Vector3d& lo,
                    const Eigen::Vector3d& hi, double t_max, double& t_enter) {
  double t0 = 0.0, t1 = t_max;
  for (int i = 0; i < 3; ++i) {
    double ta = (lo[i] - o[i]) * inv_d[i];
    double tb = (hi[i] - o[i]) * inv_d[i];
    if (ta > tb) std::swap(ta, tb);
    if (ta > t0) t0 = ta;
    if (tb < t1) t1 = tb;
  }
  const double slack = 1e-9 * (1.0 + std::abs(t0));
  if (t0 > t1 + slack) return false;
  t_enter = t0;
  return true;
}

}  // namespace

MeshTree::Hit MeshTree::first_hit(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& direction,
                                  double max_distance_m) const {
  Hit best;
  const double norm = direction.norm();
  if (nodes_.empty() || !(norm > 0.0) || !std::isfinite(norm) || !origin_m.allFinite()) return best;
  const Eigen::Vector3d d = direction / norm;
  const Eigen::Vector3d inv_d = d.cwiseInverse();  // +-inf for a zero component
  double best_t = max_distance_m;
  struct Entry {
    uint32_t node;
    double t_enter;
  };
  std::array<Entry, 2 * kMaxDepthLimit + 4> stack;
  int top = 0;
  double t_root = 0.0;
  if (!ray_enters_box(origin_m, inv_d, nodes_[0].lo, nodes_[0].hi, best_t, t_root)) return best;
  stack[top++] = {0, t_root};
  while (top > 0) {
    const Entry e = stack[--top];
    if (e.t_enter > best_t) continue;
    const Node& n = nodes_[e.node];
    if (n.count > 0) {
      for (uint32_t k = n.first; k < n.first + n.count; ++k) {
        const auto t = ray_triangle_intersection(origin_m, d, a_[k], b_[k], c_[k]);
        if (t && *t < best_t) {
          best_t = *t;
          best.distance_m = *t;
          best.triangle = tri_index_[k];
        }
      }
      continue;
    }
    const uint32_t left = e.node + 1, right = n.first;
    double tl = 0.0, tr = 0.0;
    const bool hit_left = ray_enters_box(origin_m, inv_d, nodes_[left].lo, nodes_[left].hi, best_t, tl);
    const bool hit_right = ray_enters_box(origin_m, inv_d, nodes_[right].lo, nodes_[right].hi, best_t, tr);
    // Push the farther child first so the nearer one is expanded next.
    if (hit_left && hit_right) {
      const bool left_first = tl <= tr;
      stack[top++] = {left_first ? right : left, left_first ? tr : tl};
      stack[top++] = {left_first ? left : right, left_first ? tl : tr};
    } else if (hit_left) {
      stack[top++] = {left, tl};
    } else if (hit_right) {
      stack[top++] = {right, tr};
    }
  }
  if (best.found()) best.point_m = origin_m + best.distance_m * d;
  return best;
}

}  // namespace auvkit::eval
