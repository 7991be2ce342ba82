#include "eval/mesh.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "eval/tests/test_meshes.h"

namespace auvkit::eval {
namespace {

using test_meshes::grid_plane;
using test_meshes::icosphere;
using test_meshes::torus;
using test_meshes::unit_cube;

double uniform(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

TEST(ClosestPoint, FindsEachVoronoiRegionOfTheUnitTriangleByHand) {
  const Eigen::Vector3d a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  struct Case {
    Eigen::Vector3d p, expected;
  };
  const Case cases[] = {
      {{0.25, 0.25, 1}, {0.25, 0.25, 0}},  // face: straight below, distance 1
      {{-1, -1, 0}, {0, 0, 0}},            // beyond vertex a
      {{2, -0.5, 0.3}, {1, 0, 0}},         // beyond vertex b
      {{-0.2, 3, 0}, {0, 1, 0}},           // beyond vertex c
      {{0.5, -1, 0}, {0.5, 0, 0}},         // beyond edge ab
      {{-2, 0.4, 0}, {0, 0.4, 0}},         // beyond edge ac
      {{1, 1, 0}, {0.5, 0.5, 0}},          // beyond edge bc: distance sqrt(0.5)
  };
  for (const Case& k : cases) {
    EXPECT_LT((closest_point_on_triangle(k.p, a, b, c) - k.expected).norm(), 1e-15) << k.p.transpose();
  }
  EXPECT_DOUBLE_EQ(point_triangle_distance({1, 1, 0}, a, b, c), std::sqrt(0.5));
}

TEST(ClosestPoint, AgreesWithADenseSampleOfRandomTriangles) {
  // The exact distance is never more than the distance to any point of the triangle, and a barycentric
  // grid of spacing h comes within h * (longest edge) of the closest point.
  std::mt19937_64 rng(11);
  const int kGrid = 150;
  for (int trial = 0; trial < 60; ++trial) {
    Eigen::Vector3d v[3];
    for (auto& x : v)
      x = Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)) * 4.0 - Eigen::Vector3d::Constant(2);
    const Eigen::Vector3d p =
        Eigen::Vector3d(uniform(rng), uniform(rng), uniform(rng)) * 6.0 - Eigen::Vector3d::Constant(3);
    const double exact = point_triangle_distance(p, v[0], v[1], v[2]);
    double sampled = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= kGrid; ++i) {
      for (int j = 0; i + j <= kGrid; ++j) {
        const double s = static_cast<double>(i) / kGrid, t = static_cast<double>(j) / kGrid;
        sampled = std::min(sampled, (p - (v[0] + s * (v[1] - v[0]) + t * (v[2] - v[0]))).norm());
      }
    }
    const double longest = std::max({(v[1] - v[0]).norm(), (v[2] - v[1]).norm(), (v[0] - v[2]).norm()});
    EXPECT_LE(exact, sampled + 1e-12) << "trial " << trial;
    EXPECT_GE(exact, sampled - 2.0 * longest / kGrid) << "trial " << trial;
  }
}

TEST(ClosestPoint, HandlesDegenerateTriangles) {
  // Collinear corners: the segment from (0,0,0) to (2,0,0). Coincident: the point itself.
  EXPECT_NEAR(point_triangle_distance({1, 1, 0}, {0, 0, 0}, {2, 0, 0}, {1, 0, 0}), 1.0, 1e-15);
  EXPECT_NEAR(point_triangle_distance({3, 0, 0}, {0, 0, 0}, {2, 0, 0}, {1, 0, 0}), 1.0, 1e-15);
  EXPECT_NEAR(point_triangle_distance({0, 3, 4}, {0, 0, 0}, {0, 0, 0}, {0, 0, 0}), 5.0, 1e-15);
}

TEST(Sampling, IsUniformByAreaInsideTheTrianglesAndDeterministic) {
  // Two triangles of areas 1 and 3 (legs 1 x 2 and 2 x 3): a quarter of the samples on the first.
  TriangleMesh m;
  m.vertices_m = {{0, 0, 0}, {1, 0, 0}, {0, 2, 0}, {10, 0, 0}, {12, 0, 0}, {10, 3, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  const std::size_t n = 40000;
  const std::vector<SurfaceSample> s = sample_surface(m, n, 42);
  std::size_t first = 0;
  for (const SurfaceSample& x : s) {
    const auto& t = m.triangles[x.triangle];
    ASSERT_LT(point_triangle_distance(x.point_m, m.vertices_m[t[0]], m.vertices_m[t[1]], m.vertices_m[t[2]]),
              1e-12);
    first += x.triangle == 0;
  }
  // Binomial standard deviation sqrt(n 0.25 0.75) = 87: allow 5 of them.
  EXPECT_NEAR(static_cast<double>(first), 0.25 * n, 5 * 87.0);
  // Within the first triangle, half the area lies below y = 2 (1 - 1/sqrt 2) = 0.586 (similar triangles).
  std::size_t low = 0;
  for (const SurfaceSample& x : s)
    low += x.triangle == 0 && x.point_m.y() < 2.0 * (1.0 - 1.0 / std::sqrt(2.0));
  EXPECT_NEAR(static_cast<double>(low) / static_cast<double>(first), 0.5, 0.02);
  // Same seed, same samples; another seed, other samples.
  EXPECT_EQ(sample_surface(m, 10, 42)[7].point_m, s[7].point_m);
  EXPECT_NE(sample_surface(m, 10, 43)[7].point_m, s[7].point_m);
  // No area, no samples.
  TriangleMesh flat;
  flat.vertices_m = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  flat.triangles = {{0, 1, 2}};
  EXPECT_THROW(sample_surface(flat, 10, 1), core::InputError);
}

TEST(Watertight, UnitCubeIsClosedWithGenusZero) {
  const WatertightResult r = check_watertight(unit_cube());
  EXPECT_TRUE(r.watertight);
  EXPECT_EQ(r.vertices, 8u);
  EXPECT_EQ(r.edges, 18u);  // 12 cube edges + 6 face diagonals
  EXPECT_EQ(r.triangles, 12u);
  EXPECT_EQ(r.euler_characteristic, 2);  // 8 - 18 + 12
  ASSERT_TRUE(r.genus.has_value());
  EXPECT_EQ(*r.genus, 0);
  EXPECT_EQ(r.components, 1u);
  EXPECT_GT(test_meshes::signed_volume(unit_cube()), 0.0);  // outward, as the helper promises
}

TEST(Watertight, RemovingOneFaceLeavesFourBoundaryEdges) {
  TriangleMesh m = unit_cube();
  m.triangles.erase(m.triangles.begin(), m.triangles.begin() + 2);  // the z = 0 face
  const WatertightResult r = check_watertight(m);
  EXPECT_FALSE(r.watertight);
  // The square's four sides now have one triangle each; its diagonal is gone with both triangles.
  EXPECT_EQ(r.boundary_edges, 4u);
  EXPECT_EQ(r.edges, 17u);
  EXPECT_EQ(r.euler_characteristic, 1);  // 8 - 17 + 10: a disc
  EXPECT_FALSE(r.genus.has_value());
}

TEST(Watertight, FindsMisorientedAndNonManifoldEdges) {
  TriangleMesh flipped = unit_cube();
  std::swap(flipped.triangles[0][1], flipped.triangles[0][2]);
  // Its three edges are now traversed in the same direction as by their neighbours.
  const WatertightResult f = check_watertight(flipped);
  EXPECT_EQ(f.misoriented_edges, 3u);
  EXPECT_FALSE(f.watertight);

  TriangleMesh fin = unit_cube();
  fin.vertices_m.emplace_back(0.5, 0.5, 2.0);
  fin.triangles.push_back({4, 5, 8});  // a third triangle on the top edge 4-5
  const WatertightResult n = check_watertight(fin);
  EXPECT_EQ(n.non_manifold_edges, 1u);
  EXPECT_EQ(n.boundary_edges, 2u);  // 5-8 and 8-4
  EXPECT_FALSE(n.watertight);

  TriangleMesh degenerate = unit_cube();
  degenerate.triangles.push_back({0, 0, 1});
  const WatertightResult d = check_watertight(degenerate);
  EXPECT_EQ(d.degenerate_triangles, 1u);
  EXPECT_TRUE(d.watertight);  // left out of the topology
}

TEST(Watertight, TorusHasGenusOneAndTwoCubesTwoComponents) {
  const WatertightResult t = check_watertight(torus(24, 12, 3.0, 1.0));
  EXPECT_TRUE(t.watertight);
  EXPECT_EQ(t.euler_characteristic, 0);  // V - E + F = nm - 3nm + 2nm
  ASSERT_TRUE(t.genus.has_value());
  EXPECT_EQ(*t.genus, 1);

  TriangleMesh two = unit_cube();
  const TriangleMesh other = unit_cube();
  for (const auto& v : other.vertices_m) two.vertices_m.push_back(v + Eigen::Vector3d(5, 0, 0));
  for (const auto& f : other.triangles) two.triangles.push_back({f[0] + 8, f[1] + 8, f[2] + 8});
  const WatertightResult r = check_watertight(two);
  EXPECT_EQ(r.components, 2u);
  EXPECT_EQ(r.euler_characteristic, 4);
  EXPECT_EQ(*r.genus, 0);
}

TEST(Weld, TurnsATriangleSoupBackIntoAClosedCube) {
  const TriangleMesh cube = unit_cube();
  TriangleMesh soup;
  for (const auto& f : cube.triangles) {
    const uint32_t base = static_cast<uint32_t>(soup.vertices_m.size());
    for (uint32_t k : f)
      soup.vertices_m.push_back(cube.vertices_m[k] + Eigen::Vector3d::Constant(1e-9 * base));
    soup.triangles.push_back({base, base + 1, base + 2});
  }
  EXPECT_EQ(check_watertight(soup).boundary_edges, 36u);
  EXPECT_FALSE(check_watertight(weld_vertices(soup, 0.0)).watertight);  // jittered: not exact duplicates
  const TriangleMesh welded = weld_vertices(soup, 1e-6);
  EXPECT_EQ(welded.vertices_m.size(), 8u);
  EXPECT_TRUE(check_watertight(welded).watertight);
}

TEST(CompareMeshes, SphereAgainstItselfIsPerfect) {
  const TriangleMesh s = icosphere(3, 1.0);
  MeshCompareOptions o;
  o.samples = 5000;
  o.threshold_m = 0.01;
  const MeshCompareResult r = compare_meshes(s, s, o);
  EXPECT_LT(r.chamfer_m, 1e-12);
  EXPECT_LT(r.hausdorff_m, 1e-12);
  EXPECT_DOUBLE_EQ(r.precision, 1.0);
  EXPECT_DOUBLE_EQ(r.recall, 1.0);
  EXPECT_DOUBLE_EQ(r.fscore, 1.0);
  EXPECT_NEAR(r.normal_consistency, 1.0, 1e-12);
}

TEST(CompareMeshes, ChamferOfConcentricSpheresIsTheRadiusDifference) {
  // Radii 1 and 1.1. Each sphere is a polyhedron whose faces lie up to the sagitta below the sphere
  // (icosphere level 4: edges ~0.062 r, sagitta ~ e^2 / 8 r ~ 5e-4 r), so distances are 0.1 within ~1e-3.
  const TriangleMesh a = icosphere(4, 1.0), b = icosphere(4, 1.1);
  MeshCompareOptions o;
  o.samples = 20000;
  o.threshold_m = 0.05;
  const MeshCompareResult r = compare_meshes(b, a, o);
  EXPECT_NEAR(r.chamfer_m, 0.1, 2e-3);
  EXPECT_NEAR(r.accuracy_m.mean, 0.1, 2e-3);
  EXPECT_NEAR(r.completeness_m.mean, 0.1, 2e-3);
  EXPECT_NEAR(r.hausdorff_m, 0.1, 3e-3);
  EXPECT_DOUBLE_EQ(r.fscore, 0.0);  // every distance ~0.1 > tau = 0.05
  EXPECT_GT(r.normal_consistency, 0.99);
  o.threshold_m = 0.2;
  EXPECT_DOUBLE_EQ(compare_meshes(b, a, o).fscore, 1.0);
}

TEST(CompareMeshes, ParallelSquaresHalfAMetreApartByHand) {
  // Every sample of either square lies straight above or below the other, 0.5 m away: accuracy =
  // completeness = Chamfer = Hausdorff = 0.5; P = R = F = 1 at tau 0.6 and 0 at tau 0.4; parallel normals.
  const TriangleMesh lower = grid_plane(4, 4, 1.0, 0.0), upper = grid_plane(3, 5, 1.0, 0.5);
  MeshCompareOptions o;
  o.samples = 2000;
  o.threshold_m = 0.6;
  const MeshCompareResult r = compare_meshes(upper, lower, o);
  EXPECT_NEAR(r.accuracy_m.min, 0.5, 1e-12);
  EXPECT_NEAR(r.accuracy_m.max, 0.5, 1e-12);
  EXPECT_NEAR(r.completeness_m.mean, 0.5, 1e-12);
  EXPECT_NEAR(r.chamfer_m, 0.5, 1e-12);
  EXPECT_NEAR(r.hausdorff_m, 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(r.fscore, 1.0);
  EXPECT_NEAR(r.normal_consistency, 1.0, 1e-12);
  EXPECT_NEAR(r.truth_area_m2, 1.0, 1e-12);
  o.threshold_m = 0.4;
  EXPECT_DOUBLE_EQ(compare_meshes(upper, lower, o).fscore, 0.0);
}

TEST(CompareMeshes, MeasuresAMissingPartAsIncompleteButAccurate) {
  // The reconstruction is the truth's left half (x < 0.5): everything it has is right (accuracy 0,
  // precision 1) but half the truth is missing. A truth sample at x is max(0, x - 0.5) from the half, so
  // it counts for recall at tau = 0.1 when x < 0.6: recall = 0.6, F = 2 * 1 * 0.6 / 1.6 = 0.75.
  const TriangleMesh truth = grid_plane(10, 10, 1.0);
  TriangleMesh half = truth;
  half.triangles.clear();
  for (const auto& f : truth.triangles) {
    const double cx =
        (truth.vertices_m[f[0]].x() + truth.vertices_m[f[1]].x() + truth.vertices_m[f[2]].x()) / 3;
    if (cx < 0.5) half.triangles.push_back(f);
  }
  MeshCompareOptions o;
  o.samples = 20000;
  o.threshold_m = 0.1;
  const MeshEvalResult r = evaluate_mesh(half, truth, o);
  EXPECT_NEAR(r.comparison.accuracy_m.max, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(r.comparison.precision, 1.0);
  EXPECT_NEAR(r.comparison.recall, 0.6, 0.015);  // binomial sd sqrt(0.24 / 20000) = 0.0035
  EXPECT_NEAR(r.comparison.fscore, 0.75, 0.012);
  EXPECT_NEAR(r.comparison.completeness_m.max, 0.5, 1e-3);  // the far edge x = 1
  EXPECT_FALSE(r.topology.watertight);
  EXPECT_NE(r.brief().find("mesh.topology.boundary_edges"), std::string::npos);
  EXPECT_EQ(r.to_json()["topology"]["watertight"], false);
}

TEST(Mesh, ValidateNamesABadIndex) {
  TriangleMesh m = unit_cube();
  m.triangles.push_back({0, 1, 99});
  try {
    m.validate("hull.ply");
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("triangle 12 uses vertex 99"), std::string::npos) << e.what();
    EXPECT_EQ(e.file(), "hull.ply");
  }
}

}  // namespace
}  // namespace auvkit::eval
