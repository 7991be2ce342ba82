#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <numbers>
#include <numeric>

#include "core/error.h"
#include "eval/mesh.h"
#include "sim/worldgen/geotiff.h"
#include "sim/worldgen/worldgen.h"
#include "testing/testing.h"

namespace auvkit::sim {
namespace {

using Eigen::Vector3d;

World world_from(const std::string& text, uint64_t seed = 7) {
  const nlohmann::json j = parse_scenario_json(text, "test.json");
  Config c(j, "test.json", "world");
  return build_world(c, seed, ".");
}

Seabed seabed_from(const std::string& text, uint64_t seed = 7) {
  return world_from(R"({"seabed": )" + text + "}", seed).seabed;
}

const char* kRichSeabed = R"({"extent_m": [100, 80], "cell_m": 0.5, "depth_m": 30, "gradient": [0.01, 0.0],
  "ridges": [{"position_m": [0, 0], "direction_deg": 30, "height_m": 2, "width_m": 5}],
  "ripples": {"wavelength_m": 4, "height_m": 0.3},
  "rocks": {"count": 20, "radius_m": [0.3, 1.0]},
  "roughness": {"amplitude_m": 0.3, "wavelength_m": 15},
  "sediment": {"fractions": {"sand": 0.6, "mud": 0.3, "gravel": 0.1}}})";

TEST(Seabed, SameSeedGivesSameBytesAndDifferentSeedDiffers) {
  const Seabed a = seabed_from(kRichSeabed, 7), b = seabed_from(kRichSeabed, 7), c = seabed_from(kRichSeabed, 8);
  ASSERT_EQ(a.depth_m.size(), 201u * 161u);
  EXPECT_EQ(0, std::memcmp(a.depth_m.data(), b.depth_m.data(), a.depth_m.size() * sizeof(float)));
  EXPECT_EQ(0, std::memcmp(a.backscatter.data(), b.backscatter.data(), a.backscatter.size() * sizeof(float)));
  EXPECT_NE(0, std::memcmp(a.depth_m.data(), c.depth_m.data(), a.depth_m.size() * sizeof(float)));
}

TEST(Seabed, GridLayoutFollowsExtentCellAndOrigin) {
  const Seabed s = seabed_from(R"({"extent_m": [100, 50], "cell_m": 2, "origin_m": [10, -20], "depth_m": 25})");
  EXPECT_EQ(s.columns, 51u);  // north
  EXPECT_EQ(s.rows, 26u);     // east
  EXPECT_DOUBLE_EQ(s.origin_north_m, 10.0);
  EXPECT_DOUBLE_EQ(s.origin_east_m, -20.0);
  EXPECT_FLOAT_EQ(s.depth_m[s.index(3, 7)], 25.0f);
  EXPECT_FLOAT_EQ(s.backscatter[0], 0.10f);  // sand by default
}

TEST(Seabed, PlaneFitRecoversTheGradient) {
  const Seabed s = seabed_from(R"({"extent_m": [200, 200], "cell_m": 2, "depth_m": 40, "gradient": [0.02, -0.01],
                                   "roughness": {"amplitude_m": 0.2, "wavelength_m": 10}})");
  // Least squares d = c0 + g_n n + g_e e over every node.
  Eigen::Matrix3d AtA = Eigen::Matrix3d::Zero();
  Eigen::Vector3d Atb = Eigen::Vector3d::Zero();
  for (std::size_t r = 0; r < s.rows; ++r) {
    for (std::size_t c = 0; c < s.columns; ++c) {
      const Eigen::Vector3d a(1.0, s.origin_north_m + c * s.cell_m, s.origin_east_m + r * s.cell_m);
      AtA += a * a.transpose();
      Atb += a * s.depth_m[s.index(r, c)];
    }
  }
  const Eigen::Vector3d x = AtA.ldlt().solve(Atb);
  EXPECT_NEAR(x[0], 40.0, 0.05);
  EXPECT_NEAR(x[1], 0.02, 1e-3);
  EXPECT_NEAR(x[2], -0.01, 1e-3);
  EXPECT_GT(s.max_depth_m() - s.min_depth_m(), 6.0 - 0.5);  // the plane spans 0.02*200 + 0.01*200 = 6 m
}

TEST(Seabed, RippleWavelengthFromZeroCrossingsAndHeightFromRange) {
  // Crests along north: the depth varies along east (the seabed's rows).
  const Seabed s = seabed_from(R"({"extent_m": [20, 200], "cell_m": 0.25, "depth_m": 30,
                                   "ripples": [{"wavelength_m": 5, "height_m": 0.4, "crest_direction_deg": 0}]})");
  const std::size_t col = s.columns / 2;
  int crossings = 0;
  double lo = 1e9, hi = -1e9;
  // Away from the one-wavelength fade at the borders.
  const std::size_t r0 = static_cast<std::size_t>(10 / s.cell_m), r1 = s.rows - r0;
  for (std::size_t r = r0; r + 1 < r1; ++r) {
    const double a = s.depth_m[s.index(r, col)] - 30.0, b = s.depth_m[s.index(r + 1, col)] - 30.0;
    if ((a < 0) != (b < 0)) ++crossings;
    lo = std::min(lo, a);
    hi = std::max(hi, a);
  }
  const double span_m = (r1 - r0 - 1) * s.cell_m;
  EXPECT_NEAR(2 * span_m / crossings, 5.0, 0.15);
  EXPECT_NEAR(hi - lo, 0.4, 0.01);
  // Along the crest (north) the depth does not change.
  EXPECT_NEAR(s.depth_m[s.index(400, 20)], s.depth_m[s.index(400, 60)], 1e-5);
}

TEST(Seabed, RidgeAndTrenchHaveTheirHeightAtTheCrest) {
  const Seabed s = seabed_from(R"({"extent_m": [100, 100], "cell_m": 1, "depth_m": 30,
      "ridges": [{"position_m": [0, -20], "direction_deg": 0, "height_m": 3, "width_m": 4}],
      "trenches": [{"position_m": [0, 20], "direction_deg": 0, "depth_m": 5, "width_m": 2}]})");
  EXPECT_NEAR(s.depth_at(10, -20), 27.0, 1e-4);
  EXPECT_NEAR(s.depth_at(10, -16), 30.0 - 3.0 * std::exp(-0.5), 1e-4);  // one width (sigma) off the crest
  EXPECT_NEAR(s.depth_at(-30, 20), 35.0, 1e-4);
  EXPECT_NEAR(s.depth_at(0, 0), 30.0, 1e-3);
}

TEST(Seabed, RocksRaiseTheSeabedAndAreRock) {
  const Seabed s = seabed_from(R"({"extent_m": [50, 50], "cell_m": 0.25, "depth_m": 20,
                                   "rocks": {"count": 5, "radius_m": [1, 1], "height_ratio": [0.5, 0.5]}})");
  EXPECT_NEAR(s.min_depth_m(), 19.5, 0.05);  // a bump of 0.5 m (overlaps could add: then it is < 19.5)
  EXPECT_FLOAT_EQ(s.max_depth_m(), 20.0f);
  const auto rock = std::count(s.backscatter.begin(), s.backscatter.end(), 0.35f);
  EXPECT_GT(rock, 5 * 10);
}

TEST(Seabed, SedimentFractionsAreHonoured) {
  const Seabed s = seabed_from(R"({"extent_m": [200, 200], "cell_m": 1, "depth_m": 20,
      "sediment": {"fractions": {"sand": 0.5, "mud": 0.25, "rock": 0.25}, "patch_size_m": 20,
                   "reflectivity": {"rock": 0.6}}})");
  const double n = static_cast<double>(s.backscatter.size());
  EXPECT_NEAR(std::count(s.backscatter.begin(), s.backscatter.end(), 0.10f) / n, 0.5, 0.01);
  EXPECT_NEAR(std::count(s.backscatter.begin(), s.backscatter.end(), 0.03f) / n, 0.25, 0.01);
  EXPECT_NEAR(std::count(s.backscatter.begin(), s.backscatter.end(), 0.6f) / n, 0.25, 0.01);
}

TEST(Seabed, UnknownKeyAndBadValueNameTheJsonPath) {
  try {
    seabed_from(R"({"depth_m": 20, "ripple": {}})");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("world.seabed.ripple"), std::string::npos) << e.what();
  }
  try {
    seabed_from(R"({"ridges": [{"height_m": 2, "width_m": -1}]})");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("world.seabed.ridges[0].width_m"), std::string::npos) << e.what();
  }
  // 1.2 m ripples on a 1 m grid would alias into a coarse false pattern.
  try {
    seabed_from(R"({"cell_m": 1, "ripples": {"wavelength_m": 1.2, "height_m": 0.1}})");
    FAIL() << "no error";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("world.seabed.ripples.wavelength_m"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("cell_m <= 0.3"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(seabed_from(R"({"cell_m": 0.3, "ripples": {"wavelength_m": 1.2, "height_m": 0.1}})"));
}

// Largest gap between a vertex of o and the seabed below it, and the smallest (negative: below the seabed).
std::pair<double, double> vertex_clearance(const WorldObject& o, const Seabed& s) {
  double lo = 1e9, hi = -1e9;
  for (const auto& v : o.mesh.vertices_m) {
    const Vector3d w = o.orientation * v + o.position_m;
    const double gap = s.depth_at(w.x(), w.y()) - w.z();
    lo = std::min(lo, gap);
    hi = std::max(hi, gap);
  }
  return {lo, hi};
}

TEST(Objects, RestingObjectsTouchTheSeabedWithoutSinkingIn) {
  const World w = world_from(R"({"seabed": {"extent_m": [100, 100], "depth_m": 30, "gradient": [0.05, 0.02]},
    "objects": [{"id": 1, "class": "mine_like", "shape": "sphere", "position_m": [10, 5], "radius_m": 0.5},
                {"id": 2, "shape": "cylinder", "position_m": [-10, 5], "diameter_m": 0.53, "length_m": 2, "yaw_deg": 40},
                {"id": 3, "shape": "box", "position_m": [0, -20], "size_m": [2, 1, 0.5], "roll_deg": 10},
                {"id": 4, "shape": "wreck", "position_m": [20, 20], "length_m": 25},
                {"id": 5, "shape": "debris", "position_m": [-20, -20]},
                {"id": 6, "shape": "sphere", "position_m": [0, 0, 12], "radius_m": 1}]})");
  ASSERT_EQ(w.objects.size(), 6u);
  for (std::size_t i = 0; i < 5; ++i) {
    const auto [lo, hi] = vertex_clearance(w.objects[i], w.seabed);
    EXPECT_NEAR(lo, 0.0, 1e-9) << to_string(w.objects[i].shape);
    EXPECT_GT(hi, 0.2) << to_string(w.objects[i].shape);
  }
  // The sphere's centre is one radius above the plane's depth (less a little: the plane slopes under it).
  EXPECT_NEAR(w.objects[0].position_m.z(), w.seabed.depth_at(10, 5) - 0.5, 0.01);
  EXPECT_DOUBLE_EQ(w.objects[5].position_m.z(), 12.0);  // explicit depth kept
  EXPECT_EQ(w.objects[0].class_name, "mine_like");
  EXPECT_EQ(w.objects[3].class_name, "wreck");
  EXPECT_NEAR(w.objects[1].size_m.x(), 2.0, 1e-9);
  EXPECT_NEAR(w.objects[3].size_m.x(), 25.0, 1e-9);
  EXPECT_NEAR(w.objects[0].horizontal_radius_m(), 0.5, 1e-9);
}

TEST(Objects, EveryShapeIsWatertight) {
  Rng rng(3);
  const std::vector<std::pair<std::string, eval::TriangleMesh>> meshes = {
      {"sphere", make_sphere_mesh(1.0)},       {"cylinder", make_cylinder_mesh(0.3, 2.0)},
      {"box", make_box_mesh(Vector3d(1, 2, 3))}, {"debris", make_debris_mesh(Vector3d(3, 3, 0.5), rng)},
      {"wreck", make_wreck_mesh(Vector3d(30, 6, 5))}};
  for (const auto& [name, mesh] : meshes) {
    const auto r = eval::check_watertight(mesh);
    EXPECT_TRUE(r.watertight) << name << ": " << r.brief();
    EXPECT_EQ(r.degenerate_triangles, 0u) << name;
  }
  // Outward winding: the divergence-theorem volume of the unit-radius sphere is close to 4/3 pi.
  const auto sphere = make_sphere_mesh(1.0);
  double v = 0;
  for (const auto& t : sphere.triangles) {
    v += sphere.vertices_m[t[0]].dot(sphere.vertices_m[t[1]].cross(sphere.vertices_m[t[2]])) / 6;
  }
  EXPECT_NEAR(v, 4.0 / 3.0 * std::numbers::pi, 0.1);  // inscribed: 1.6 % smaller
  EXPECT_LT(v, 4.0 / 3.0 * std::numbers::pi);
  EXPECT_NEAR(make_box_mesh(Vector3d(1, 2, 3)).area_m2(), 2 * (2 + 3 + 6), 1e-9);
}

TEST(Objects, DriftFollowsTheCurrentAndVelocityIsExplicit) {
  const World w = world_from(R"({"current_mps": [0.2, -0.1, 0], "seabed": {"depth_m": 30},
    "objects": [{"shape": "sphere", "position_m": [0, 0, 10], "drift": true},
                {"shape": "box", "position_m": [5, 0], "velocity_mps": [0, 0.5]},
                {"shape": "box", "position_m": [9, 0]}]})");
  EXPECT_TRUE(w.objects[0].velocity_mps.isApprox(Vector3d(0.2, -0.1, 0)));
  EXPECT_TRUE(w.objects[1].velocity_mps.isApprox(Vector3d(0, 0.5, 0)));
  EXPECT_FALSE(w.objects[2].moving());
  EXPECT_EQ(w.objects[2].id, 3u);  // default ids count from 1
  EXPECT_TRUE(w.objects[0].position_at(10).isApprox(Vector3d(2, -1, 10)));
}

TEST(Objects, RandomObjectsAreSeededSeparatedAndInTheirRegion) {
  const std::string text = R"({"seabed": {"extent_m": [200, 200], "depth_m": 30},
    "objects": [{"id": 10, "shape": "sphere", "position_m": [0, 0]}],
    "random_objects": {"count": 25, "classes": ["mine_like", "rock"], "shapes": ["sphere", "cylinder", "box", "debris"],
                       "min_separation_m": 10, "region": {"min_m": [-60, -60], "max_m": [60, 60]}}})";
  const World a = world_from(text, 1), b = world_from(text, 1), c = world_from(text, 2);
  ASSERT_EQ(a.objects.size(), 26u);
  EXPECT_EQ(a.objects[1].id, 11u);
  for (std::size_t i = 0; i < a.objects.size(); ++i) {
    EXPECT_EQ(a.objects[i].position_m, b.objects[i].position_m);
    EXPECT_LE(std::fabs(a.objects[i].position_m.x()), 60.0);
    EXPECT_LE(std::fabs(a.objects[i].position_m.y()), 60.0);
    for (std::size_t j = 0; j < i; ++j) {
      EXPECT_GE((a.objects[i].position_m.head<2>() - a.objects[j].position_m.head<2>()).norm(), 10.0);
    }
    const auto [lo, hi] = vertex_clearance(a.objects[i], a.seabed);
    EXPECT_NEAR(lo, 0.0, 1e-9);
  }
  EXPECT_NE(a.objects[5].position_m, c.objects[5].position_m);
}

TEST(Structures, SternPartsAreWatertightAndWhereTheOptionsSay) {
  SternOptions o;
  const auto parts = make_stern_parts(o);
  ASSERT_EQ(parts.size(), 4u);
  for (const auto& p : parts) {
    const auto r = eval::check_watertight(p.mesh);
    EXPECT_TRUE(r.watertight) << p.part << ": " << r.brief();
    EXPECT_EQ(r.degenerate_triangles, 0u) << p.part;
  }
  EXPECT_EQ(parts[2].part, "propeller");
  EXPECT_EQ(eval::check_watertight(parts[2].mesh).components, 1u + o.blades);  // hub + blades
  // Propeller tip circle: every vertex within D/2 of the shaft axis, some at the tip.
  double max_r = 0;
  for (const auto& v : parts[2].mesh.vertices_m) max_r = std::max(max_r, std::hypot(v.y(), v.z() - o.shaft_depth_m()));
  EXPECT_NEAR(max_r, o.propeller_diameter_m / 2, 0.02);
  // Hull draft at its forward end, deck at the freeboard.
  const Vector3d hull = mesh_extent(parts[0].mesh);
  EXPECT_NEAR(hull.x(), o.hull_length_m, 1e-9);
  EXPECT_NEAR(hull.y(), o.beam_m, 1e-6);
  EXPECT_NEAR(hull.z(), o.draft_m + o.freeboard_m, 1e-6);
  // Rudder: chord and height.
  const Vector3d rudder = mesh_extent(parts[3].mesh);
  EXPECT_NEAR(rudder.x(), o.rudder_chord_m, 1e-9);
  EXPECT_NEAR(rudder.z(), o.rudder_height_m, 1e-9);
  EXPECT_NEAR(rudder.y(), o.rudder_thickness_ratio * o.rudder_chord_m, 0.02);
}

TEST(Structures, ProceduralSternIsPlacedAndNamedPerPart) {
  const World w = world_from(R"({"seabed": {"depth_m": 30},
    "structures": [{"name": "ship", "procedural": "stern", "position_m": [50, 10, 0], "yaw_deg": 90, "blades": 5}]})");
  ASSERT_EQ(w.structures.size(), 4u);
  EXPECT_EQ(w.structures[0].name, "ship/hull");
  EXPECT_EQ(w.structures[2].name, "ship/propeller");
  EXPECT_EQ(eval::check_watertight(w.structures[2].mesh).components, 6u);
  // Yaw 90 deg: the hull runs east from the transom at (50, 10).
  const Vector3d lo = std::accumulate(w.structures[0].mesh.vertices_m.begin(), w.structures[0].mesh.vertices_m.end(),
                                      Vector3d(1e9, 1e9, 1e9), [](Vector3d a, const Vector3d& v) { return Vector3d(a.cwiseMin(v)); });
  EXPECT_NEAR(lo.y(), 10.0, 1e-6);
  EXPECT_NEAR(lo.x(), 40.0, 1e-6);  // half the 20 m beam
}

TEST(Structures, FileStructuresAndMeshObjectsAreScaledAndPlaced) {
  testing::TempDir dir;
  // A unit cube from (0, 0, 0) to (1, 1, 1), outward faces.
  std::ofstream(dir / "cube.obj") << "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n"
                                     "f 1 3 2\nf 1 4 3\nf 5 6 7\nf 5 7 8\nf 1 2 6\nf 1 6 5\n"
                                     "f 2 3 7\nf 2 7 6\nf 3 4 8\nf 3 8 7\nf 4 1 5\nf 4 5 8\n";
  const nlohmann::json j = parse_scenario_json(R"({"seabed": {"depth_m": 30},
      "structures": [{"name": "pier", "file": "cube.obj", "scale": 10, "position_m": [5, 6, 7], "reflectivity": 0.6}],
      "objects": [{"shape": "mesh", "file": "cube.obj", "scale": 2, "position_m": [1, 2]}]})", "s.json");
  Config c(j, "s.json", "world");
  const World w = build_world(c, 1, dir.path());
  ASSERT_EQ(w.structures.size(), 1u);
  EXPECT_EQ(w.structures[0].name, "pier");
  EXPECT_FLOAT_EQ(w.structures[0].reflectivity, 0.6f);
  EXPECT_TRUE(eval::check_watertight(w.structures[0].mesh).watertight);
  Vector3d lo = w.structures[0].mesh.vertices_m[0], hi = lo;
  for (const auto& v : w.structures[0].mesh.vertices_m) lo = lo.cwiseMin(v), hi = hi.cwiseMax(v);
  EXPECT_TRUE(lo.isApprox(Vector3d(5, 6, 7)));
  EXPECT_TRUE(hi.isApprox(Vector3d(15, 16, 17)));
  // The mesh object is centred on its bounding box and rests on the 30 m seabed: centre at 29 m.
  ASSERT_EQ(w.objects.size(), 1u);
  EXPECT_TRUE(w.objects[0].size_m.isApprox(Vector3d(2, 2, 2)));
  EXPECT_NEAR(w.objects[0].position_m.z(), 29.0, 1e-9);
  // A missing file names itself.
  const nlohmann::json bad = parse_scenario_json(R"({"structures": [{"file": "nope.stl"}]})", "s.json");
  Config cb(bad, "s.json", "world");
  try {
    build_world(cb, 1, dir.path());
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nope.stl"), std::string::npos) << e.what();
  }
}

// A minimal TIFF writer for the reader's tests: one IFD, tags sorted, values after the IFD.
struct TiffSpec {
  bool big_endian = false;
  bool tiled = false;
  bool int16 = false;
  std::size_t width = 4, height = 3;
  std::vector<double> values;  // row-major, row 0 = north
};

std::vector<unsigned char> make_tiff(const TiffSpec& t) {
  std::vector<unsigned char> out;
  auto put = [&](uint64_t v, int n) {
    for (int i = 0; i < n; ++i) out.push_back(static_cast<unsigned char>(t.big_endian ? v >> (8 * (n - 1 - i)) : v >> (8 * i)));
  };
  auto put_sample = [&](double v) {
    if (t.int16) {
      put(static_cast<uint16_t>(static_cast<int16_t>(v)), 2);
    } else {
      const float f = static_cast<float>(v);
      uint32_t u;
      std::memcpy(&u, &f, 4);
      put(u, 4);
    }
  };
  out.push_back(t.big_endian ? 'M' : 'I');
  out.push_back(t.big_endian ? 'M' : 'I');
  put(42, 2);
  put(0, 4);  // IFD offset, patched below
  // Pixel data: strips of 2 rows, or 2 x 2 tiles (padded).
  std::vector<uint32_t> offsets, counts;
  const std::size_t bw = t.tiled ? 2 : t.width, bh = 2;
  for (std::size_t by = 0; by < (t.height + bh - 1) / bh; ++by) {
    for (std::size_t bx = 0; bx < (t.width + bw - 1) / bw; ++bx) {
      offsets.push_back(static_cast<uint32_t>(out.size()));
      const std::size_t rows = t.tiled ? bh : std::min(bh, t.height - by * bh);
      for (std::size_t y = 0; y < rows; ++y) {
        for (std::size_t x = 0; x < bw; ++x) {
          const std::size_t i = bx * bw + x, j = by * bh + y;
          put_sample(i < t.width && j < t.height ? t.values[j * t.width + i] : 0.0);
        }
      }
      counts.push_back(static_cast<uint32_t>(out.size() - offsets.back()));
    }
  }
  struct Tag {
    uint16_t id, type;
    std::vector<double> v;
  };
  std::vector<Tag> tags = {{256, 3, {double(t.width)}}, {257, 3, {double(t.height)}}, {258, 3, {t.int16 ? 16.0 : 32.0}},
                           {259, 3, {1}}, {277, 3, {1}}, {339, 3, {t.int16 ? 2.0 : 3.0}},
                           {33550, 12, {2.0, 2.0, 0.0}}, {33922, 12, {0, 0, 0, 1000, 5000, 0}}};
  std::vector<double> off(offsets.begin(), offsets.end()), cnt(counts.begin(), counts.end());
  if (t.tiled) {
    tags.insert(tags.end(), {{322, 3, {double(bw)}}, {323, 3, {double(bh)}}, {324, 4, off}, {325, 4, cnt}});
  } else {
    tags.insert(tags.end(), {{273, 4, off}, {278, 3, {double(bh)}}, {279, 4, cnt}});
  }
  std::sort(tags.begin(), tags.end(), [](const Tag& a, const Tag& b) { return a.id < b.id; });
  while (out.size() % 2) out.push_back(0);
  const auto ifd = static_cast<uint32_t>(out.size());
  for (int i = 0; i < 4; ++i) out[4 + i] = static_cast<unsigned char>(t.big_endian ? ifd >> (8 * (3 - i)) : ifd >> (8 * i));
  put(tags.size(), 2);
  std::size_t extra = ifd + 2 + 12 * tags.size() + 4;
  std::vector<unsigned char> tail;
  std::vector<std::pair<std::size_t, const Tag*>> deferred;
  for (const auto& tag : tags) {
    const int size = tag.type == 3 ? 2 : tag.type == 4 ? 4 : 8;
    put(tag.id, 2);
    put(tag.type, 2);
    put(tag.v.size(), 4);
    if (size * tag.v.size() <= 4) {
      std::size_t written = 0;
      for (double v : tag.v) put(static_cast<uint64_t>(v), size), written += size;
      for (; written < 4; ++written) out.push_back(0);
    } else {
      put(extra, 4);
      deferred.push_back({extra, &tag});
      extra += size * tag.v.size();
    }
  }
  put(0, 4);  // no next IFD
  for (const auto& [at, tag] : deferred) {
    EXPECT_EQ(out.size(), at);
    for (double v : tag->v) {
      if (tag->type == 12) {
        uint64_t u;
        std::memcpy(&u, &v, 8);
        put(u, 8);
      } else {
        put(static_cast<uint64_t>(v), tag->type == 3 ? 2 : 4);
      }
    }
  }
  return out;
}

TEST(GeoTiff, StripsAndTilesInBothByteOrdersMapToNorthEast) {
  testing::TempDir dir;
  for (const bool big : {false, true}) {
    for (const bool tiled : {false, true}) {
      for (const bool int16 : {false, true}) {
        TiffSpec t{big, tiled, int16, 4, 3, {}};
        for (std::size_t j = 0; j < t.height; ++j) {
          for (std::size_t i = 0; i < t.width; ++i) t.values.push_back(-(10.0 + i + 10.0 * j));
        }
        const auto bytes = make_tiff(t);
        const auto path = dir / "d.tif";
        std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
        // Pixel (i, j) centre: X = 1000 + 2 (i + 0.5), Y = 5000 - 2 (j + 0.5); origin at X 1000, Y 4990.
        const Seabed s = read_geotiff_seabed(path.string(), {1000.0, 4990.0, false});
        const std::string what = std::string(big ? "big" : "little") + (tiled ? " tiled" : " strips") + (int16 ? " int16" : " float32");
        EXPECT_EQ(s.columns, 3u) << what;
        EXPECT_EQ(s.rows, 4u) << what;
        EXPECT_DOUBLE_EQ(s.cell_m, 2.0) << what;
        EXPECT_NEAR(s.depth_at(5, 3), 31.0, 1e-6) << what;  // i = 1, j = 2
        EXPECT_NEAR(s.depth_at(9, 7), 13.0, 1e-6) << what;  // i = 3, j = 0
        EXPECT_NEAR(s.depth_at(7, 1), 20.0, 1e-6) << what;  // i = 0, j = 1
      }
    }
  }
}

TEST(GeoTiff, ScenarioGeotiffAndErrors) {
  testing::TempDir dir;
  TiffSpec t;
  for (std::size_t k = 0; k < 12; ++k) t.values.push_back(-20.0);
  const auto bytes = make_tiff(t);
  std::ofstream(dir / "g.tif", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), bytes.size());
  const nlohmann::json j = parse_scenario_json(R"({"seabed": {"geotiff": {"file": "g.tif", "origin_xy_m": [1000, 4990]},
                                                    "ridges": [{"position_m": [5, 0], "direction_deg": 90, "height_m": 1, "width_m": 1}]}})", "s.json");
  Config c(j, "s.json", "world");
  const World w = build_world(c, 1, dir.path());
  EXPECT_NEAR(w.seabed.depth_at(5, 3), 19.0, 1e-5);  // on the ridge crest
  EXPECT_NEAR(w.seabed.depth_at(9, 3), 20.0 - std::exp(-8.0), 1e-5);
  EXPECT_EQ(w.seabed.backscatter.size(), 12u);

  std::ofstream(dir / "bad.tif", std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()), 40);
  EXPECT_THROW(read_geotiff_seabed((dir / "bad.tif").string(), {}), core::InputError);
  std::ofstream(dir / "text.tif") << "hello world";
  try {
    read_geotiff_seabed((dir / "text.tif").string(), {});
    FAIL();
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not a TIFF"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace auvkit::sim
