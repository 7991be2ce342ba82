#include "eval/mesh_tree.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "eval/tests/test_meshes.h"

namespace auvkit::eval {
namespace {

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

double brute_force_distance(const TriangleMesh& m, const Eigen::Vector3d& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& t : m.triangles) {
    best = std::min(best,
                    point_triangle_distance(p, m.vertices_m[t[0]], m.vertices_m[t[1]], m.vertices_m[t[2]]));
  }
  return best;
}

// A bumpy sphere plus a few hundred random triangles: overlapping boxes, slivers, all sizes.
TriangleMesh messy_mesh() {
  TriangleMesh m = test_meshes::icosphere(3, 2.0);
  std::mt19937_64 rng(5);
  for (auto& v : m.vertices_m) v *= 1.0 + 0.2 * (uniform(rng) - 0.5);
  for (int i = 0; i < 300; ++i) {
    const uint32_t base = static_cast<uint32_t>(m.vertices_m.size());
    const Eigen::Vector3d c(6 * uniform(rng) - 3, 6 * uniform(rng) - 3, 6 * uniform(rng) - 3);
    for (int k = 0; k < 3; ++k) {
      m.vertices_m.push_back(
          c + 0.5 * Eigen::Vector3d(uniform(rng) - 0.5, uniform(rng) - 0.5, uniform(rng) - 0.5));
    }
    m.triangles.push_back({base, base + 1, base + 2});
  }
  return m;
}

TEST(MeshTree, NearestEqualsBruteForce) {
  const TriangleMesh m = messy_mesh();
  const MeshTree tree(m);
  EXPECT_EQ(tree.triangle_count(), m.triangles.size());
  EXPECT_LE(tree.depth(), MeshTree::kDefaultMaxDepth);
  std::mt19937_64 rng(17);
  for (int i = 0; i < 2000; ++i) {
    const Eigen::Vector3d p(10 * uniform(rng) - 5, 10 * uniform(rng) - 5, 10 * uniform(rng) - 5);
    const MeshTree::Nearest hit = tree.nearest(p);
    ASSERT_TRUE(hit.found());
    EXPECT_NEAR(hit.distance_m, brute_force_distance(m, p), 1e-12) << p.transpose();
    // The point returned is on the triangle named, at the distance reported.
    const auto& t = m.triangles[hit.triangle];
    EXPECT_NEAR(point_triangle_distance(p, m.vertices_m[t[0]], m.vertices_m[t[1]], m.vertices_m[t[2]]),
                hit.distance_m, 1e-12);
    EXPECT_NEAR((p - hit.point_m).norm(), hit.distance_m, 1e-12);
  }
}

TEST(MeshTree, BatchQueriesAnswerLikeSingleQueriesInTheGivenOrder) {
  const TriangleMesh m = messy_mesh();
  const MeshTree tree(m);
  std::mt19937_64 rng(31);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 10000; ++i)
    points.emplace_back(10 * uniform(rng) - 5, 10 * uniform(rng) - 5, 10 * uniform(rng) - 5);
  for (unsigned threads : {1u, 2u, 0u}) {
    const std::vector<MeshTree::Nearest> hits = tree.nearest_batch(points, threads);
    ASSERT_EQ(hits.size(), points.size());
    std::size_t differ = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const MeshTree::Nearest one = tree.nearest(points[i]);
      differ += hits[i].distance_m != one.distance_m || hits[i].triangle != one.triangle;
    }
    EXPECT_EQ(differ, 0u) << threads << " threads";
  }
  EXPECT_TRUE(tree.nearest_batch({}).empty());
}

TEST(MeshTree, StaysExactWithAShallowDepthBound) {
  // Depth 2: at most 4 leaves, each holding a quarter of the triangles. Slower, still exact.
  const TriangleMesh m = messy_mesh();
  const MeshTree tree(m, 2);
  EXPECT_LE(tree.depth(), 2);
  std::mt19937_64 rng(23);
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p(8 * uniform(rng) - 4, 8 * uniform(rng) - 4, 8 * uniform(rng) - 4);
    EXPECT_NEAR(tree.nearest(p).distance_m, brute_force_distance(m, p), 1e-12);
  }
}

TEST(MeshTree, HonoursAMaximumDistanceAndAnEmptyMesh) {
  const TriangleMesh plane = test_meshes::grid_plane(4, 4, 1.0);
  const MeshTree tree(plane);
  EXPECT_FALSE(tree.nearest({0.5, 0.5, 2.0}, 1.0).found());  // 2 m away, nothing within 1 m
  const MeshTree::Nearest hit = tree.nearest({0.5, 0.5, 2.0}, 3.0);
  ASSERT_TRUE(hit.found());
  EXPECT_DOUBLE_EQ(hit.distance_m, 2.0);
  EXPECT_FALSE(MeshTree(TriangleMesh{}).nearest({0, 0, 0}).found());
}

TEST(MeshTree, AnswersAHundredThousandQueriesOnAHundredThousandTriangles) {
  // 224 x 224 quads = 100352 triangles on z = 0 over [0, 100 m]^2; 100000 points above and below it,
  // inside its footprint, so each distance is |z| exactly. (Timing is for bench/, not asserted here:
  // this runs in well under a second in a release build.)
  const TriangleMesh plane = test_meshes::grid_plane(224, 224, 100.0);
  ASSERT_EQ(plane.triangles.size(), 100352u);
  const MeshTree tree(plane);
  EXPECT_LE(tree.depth(), 20);  // a median split: log2(100352 / 8) ~ 13.6, rounded up
  std::mt19937_64 rng(29);
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < 100000; ++i)
    points.emplace_back(100 * uniform(rng), 100 * uniform(rng), 20 * uniform(rng) - 10);
  const std::vector<MeshTree::Nearest> hits = tree.nearest_batch(points);
  std::size_t wrong = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    wrong += std::abs(hits[i].distance_m - std::abs(points[i].z())) > 1e-9;
  EXPECT_EQ(wrong, 0u);
}

}  // namespace
}  // namespace auvkit::eval
