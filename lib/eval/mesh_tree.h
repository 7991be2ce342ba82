// A bounding-volume hierarchy of axis-aligned boxes over a triangle mesh, for nearest-point queries:
// the exact closest point of the whole mesh to a query point, in O(log n) typical time.
//
// Build: top down; a node's triangles are split at the median of their centroids along the longest axis
// of the centroids' bounding box (std::nth_element, O(n log n) in all), until a node holds at most
// leaf_size triangles, its centroids coincide, or it is max_depth deep (the bound keeps the tree and the
// query stack small even on pathological input; a median split reaches depth log2(n / leaf_size) anyway).
// Query: depth-first, nearer child first, a subtree skipped when the squared distance from the point to
// its box is no less than the best squared distance found so far; leaves test each triangle exactly
// (closest_point_on_triangle), so the answer equals brute force over all triangles.
// Cost: a query near the surface visits a few dozen nodes. A point equidistant from much of the mesh
// (the centre of a sphere) can prune nothing and costs a brute-force pass; real queries are not like that.
//
// Ray casting (first_hit, for occlusion tests of the coverage metric) walks the same boxes: a node is
// entered when the ray crosses its box (slab test, Kay & Kajiya 1986) before the nearest hit found so far,
// nearer child first; leaves test each triangle with the Moller-Trumbore intersection, so the answer
// equals brute force over all triangles.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <span>
#include <vector>

#include "eval/mesh.h"

namespace auvkit::eval {

// Moller & Trumbore, "Fast, minimum storage ray-triangle intersection", J. Graphics Tools 2(1), 1997:
// solve o + t d = (1 - u - v) a + u b + v c by Cramer's rule,
//   p = d x e2, det = e1 . p (e1 = b - a, e2 = c - a), s = o - a, q = s x e1,
//   u = (s . p) / det, v = (d . q) / det, t = (e2 . q) / det,
// a hit when u >= 0, v >= 0, u + v <= 1 (edges included, so a ray through a shared edge hits one of
// its triangles) and t >= 0. Both faces count. Returns t in units of |d|; none when det = 0 (the ray is
// parallel to the triangle's plane, or the triangle is degenerate).
std::optional<double> ray_triangle_intersection(const Eigen::Vector3d& origin,
                                                const Eigen::Vector3d& direction, const Eigen::Vector3d& a,
                                                const Eigen::Vector3d& b, const Eigen::Vector3d& c);

class MeshTree {
 public:
  static constexpr int kDefaultMaxDepth = 40;
  static constexpr int kDefaultLeafSize = 8;

  // Copies the triangles' corners (the mesh need not outlive the tree). Indices must be valid (see
  // TriangleMesh::validate).
  explicit MeshTree(const TriangleMesh& mesh, int max_depth = kDefaultMaxDepth,
                    int leaf_size = kDefaultLeafSize);

  struct Nearest {
    Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
    double distance_m = std::numeric_limits<double>::infinity();
    uint32_t triangle = 0;  // index into the mesh's triangles
    bool found() const { return distance_m < std::numeric_limits<double>::infinity(); }
  };

  // The closest point of the mesh to p; with max_distance_m, only points closer than it (found() false
  // when there is none, which prunes more of the tree). An empty mesh finds nothing.
  Nearest nearest(const Eigen::Vector3d& p,
                  double max_distance_m = std::numeric_limits<double>::infinity()) const;

  // nearest() for every point, answers in the order of the points and identical to one-by-one calls,
  // but faster: the points are visited in Morton (Z-curve) order, so consecutive queries walk the same
  // nodes while they are in cache (about twice as fast on 100k random points), and split over `threads`
  // threads (0 = std::thread::hardware_concurrency()).
  std::vector<Nearest> nearest_batch(std::span<const Eigen::Vector3d> points, unsigned threads = 0) const;

  struct Hit {
    Eigen::Vector3d point_m = Eigen::Vector3d::Zero();
    double distance_m = std::numeric_limits<double>::infinity();  // from the origin
    uint32_t triangle = 0;                                        // index into the mesh's triangles
    bool found() const { return distance_m < std::numeric_limits<double>::infinity(); }
  };

  // The first triangle (either face) the ray origin_m + s direction / |direction|, s >= 0, meets closer
  // than max_distance_m. found() false when none does, or when direction is zero or not finite.
  Hit first_hit(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& direction,
                double max_distance_m = std::numeric_limits<double>::infinity()) const;

  std::size_t triangle_count() const { return tri_index_.size(); }
  std::size_t node_count() const { return nodes_.size(); }
  int depth() const { return depth_; }

 private:
  struct Node {
    Eigen::Vector3d lo, hi;  // box
    uint32_t first = 0;      // leaf: first triangle slot; inner: index of the right child (left is this + 1)
    uint32_t count = 0;      // leaf: number of triangles; 0 for an inner node
  };
  int build(uint32_t begin, uint32_t end, int depth, std::vector<Eigen::Vector3d>& centroids);

  std::vector<Node> nodes_;
  std::vector<Eigen::Vector3d> a_, b_, c_;  // corners, in tree order
  std::vector<uint32_t> tri_index_;         // original triangle index, in tree order
  int max_depth_;
  int leaf_size_;
  int depth_ = 0;
};

}  // namespace auvkit::eval
