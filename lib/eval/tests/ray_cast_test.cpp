// Ray casting on the mesh tree: Moller-Trumbore against hand-computed hits, and the tree against brute
// force over every triangle on random rays.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "eval/mesh_tree.h"
#include "eval/tests/test_meshes.h"

namespace auvkit::eval {
namespace {

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

TEST(RayTriangle, HitsAtTheHandComputedDistanceFromEitherSide) {
  const Eigen::Vector3d a(0, 0, 5), b(2, 0, 5), c(0, 2, 5);
  // Straight down (NED z) from z = 1 onto the plane z = 5 inside the triangle: t = 4.
  auto t = ray_triangle_intersection({0.5, 0.5, 1}, {0, 0, 1}, a, b, c);
  ASSERT_TRUE(t.has_value());
  EXPECT_DOUBLE_EQ(*t, 4.0);
  // From below, looking up: the back face counts too.
  t = ray_triangle_intersection({0.5, 0.5, 8}, {0, 0, -1}, a, b, c);
  ASSERT_TRUE(t.has_value());
  EXPECT_DOUBLE_EQ(*t, 3.0);
  // t is in units of |d|.
  t = ray_triangle_intersection({0.5, 0.5, 1}, {0, 0, 2}, a, b, c);
  ASSERT_TRUE(t.has_value());
  EXPECT_DOUBLE_EQ(*t, 2.0);
  // Outside the triangle (u + v > 1), pointing away, parallel to the plane.
  EXPECT_FALSE(ray_triangle_intersection({1.5, 1.5, 1}, {0, 0, 1}, a, b, c));
  EXPECT_FALSE(ray_triangle_intersection({0.5, 0.5, 1}, {0, 0, -1}, a, b, c));
  EXPECT_FALSE(ray_triangle_intersection({0.5, 0.5, 5}, {1, 0, 0}, a, b, c));
  // A degenerate triangle is never hit.
  EXPECT_FALSE(ray_triangle_intersection({0.5, 0, 1}, {0, 0, 1}, a, b, Eigen::Vector3d(1, 0, 5)));
  // A ray through the shared edge of two triangles hits (edges are inclusive).
  EXPECT_TRUE(ray_triangle_intersection({1, 1, 1}, {0, 0, 1}, a, b, c));
}

TEST(MeshTreeRay, FirstHitOnACubeIsTheNearFace) {
  const MeshTree tree(test_meshes::unit_cube());
  // From x = -3 along +x through (.., 0.3, 0.6): enters at x = 0 (distance 3), face x = 0.
  const auto hit = tree.first_hit({-3, 0.3, 0.6}, {5, 0, 0});
  ASSERT_TRUE(hit.found());
  EXPECT_NEAR(hit.distance_m, 3.0, 1e-12);
  EXPECT_NEAR((hit.point_m - Eigen::Vector3d(0, 0.3, 0.6)).norm(), 0.0, 1e-12);
  // max_distance_m cuts it off; a miss finds nothing; a zero direction finds nothing.
  EXPECT_FALSE(tree.first_hit({-3, 0.3, 0.6}, {1, 0, 0}, 2.9).found());
  EXPECT_TRUE(tree.first_hit({-3, 0.3, 0.6}, {1, 0, 0}, 3.1).found());
  EXPECT_FALSE(tree.first_hit({-3, 2, 0.6}, {1, 0, 0}).found());
  EXPECT_FALSE(tree.first_hit({-3, 0.3, 0.6}, {0, 0, 0}).found());
  // From inside, the far wall: distance 0.7 to x = 1.
  const auto inside = tree.first_hit({0.3, 0.5, 0.5}, {1, 0, 0});
  ASSERT_TRUE(inside.found());
  EXPECT_NEAR(inside.distance_m, 0.7, 1e-12);
  // Axis-aligned rays along a face plane of the flat grid (zero-thickness boxes) still hit it.
  const MeshTree plane(test_meshes::grid_plane(8, 8, 4.0, 2.0));
  const auto down = plane.first_hit({1.3, 2.7, -5}, {0, 0, 1});
  ASSERT_TRUE(down.found());
  EXPECT_NEAR(down.distance_m, 7.0, 1e-12);
}

TEST(MeshTreeRay, FirstHitEqualsBruteForceOnRandomRays) {
  // A bumpy sphere and random triangles around it: overlapping boxes, slivers.
  TriangleMesh m = test_meshes::icosphere(3, 2.0);
  std::mt19937_64 rng(11);
  for (auto& v : m.vertices_m) v *= 1.0 + 0.2 * (uniform(rng) - 0.5);
  for (int i = 0; i < 300; ++i) {
    const auto base = static_cast<uint32_t>(m.vertices_m.size());
    const Eigen::Vector3d c(8 * uniform(rng) - 4, 8 * uniform(rng) - 4, 8 * uniform(rng) - 4);
    for (int k = 0; k < 3; ++k)
      m.vertices_m.push_back(c + Eigen::Vector3d(uniform(rng) - 0.5, uniform(rng) - 0.5, uniform(rng) - 0.5));
    m.triangles.push_back({base, base + 1, base + 2});
  }
  const MeshTree tree(m, MeshTree::kDefaultMaxDepth, 4);
  int hits = 0;
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d o(12 * uniform(rng) - 6, 12 * uniform(rng) - 6, 12 * uniform(rng) - 6);
    Eigen::Vector3d d(uniform(rng) - 0.5, uniform(rng) - 0.5, uniform(rng) - 0.5);
    // Half the rays aim at the sphere's region, so that many hit.
    if (i % 2 == 1) d = Eigen::Vector3d(4 * uniform(rng) - 2, 4 * uniform(rng) - 2, 4 * uniform(rng) - 2) - o;
    if (i % 10 == 0) d = Eigen::Vector3d::Unit(i % 3);  // axis-aligned: zero direction components
    const double max_distance = i % 4 == 0 ? 3.0 : std::numeric_limits<double>::infinity();
    double best = max_distance;
    bool found = false;
    for (const auto& t : m.triangles) {
      const auto s = ray_triangle_intersection(o, d.normalized(), m.vertices_m[t[0]], m.vertices_m[t[1]],
                                               m.vertices_m[t[2]]);
      if (s && *s < best) {
        best = *s;
        found = true;
      }
    }
    const auto hit = tree.first_hit(o, d, max_distance);
    ASSERT_EQ(hit.found(), found) << i;
    if (!found) continue;
    ++hits;
    EXPECT_EQ(hit.distance_m, best) << i;
    // The reported triangle is hit at that distance.
    const auto& t = m.triangles[hit.triangle];
    const auto s = ray_triangle_intersection(o, d.normalized(), m.vertices_m[t[0]], m.vertices_m[t[1]],
                                             m.vertices_m[t[2]]);
    ASSERT_TRUE(s.has_value()) << i;
    EXPECT_EQ(*s, best) << i;
  }
  EXPECT_GT(hits, 1000);  // the test exercises hits, not only misses
}

}  // namespace
}  // namespace auvkit::eval
