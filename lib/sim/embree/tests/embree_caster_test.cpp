#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <thread>

#include "eval/mesh.h"
#include "eval/mesh_io.h"
#include "sim/embree/embree_caster.h"
#include "sim/worldgen/worldgen.h"
#include "testing/testing.h"

namespace auvkit::sim {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

// A flat seabed at depth_m over [-50, 50] x [-50, 50], 1 m cells, sand (backscatter 0.1).
World flat_world(double depth_m = 30.0) {
  World w;
  Seabed& s = w.seabed;
  s.origin_north_m = s.origin_east_m = -50.0;
  s.cell_m = 1.0;
  s.rows = s.columns = 101;
  s.depth_m.assign(s.rows * s.columns, static_cast<float>(depth_m));
  s.backscatter.assign(s.rows * s.columns, 0.1f);
  return w;
}

WorldObject make_object(uint64_t id, eval::TriangleMesh mesh, const Vector3d& position_m) {
  WorldObject o;
  o.id = id;
  o.mesh = std::move(mesh);
  o.position_m = position_m;
  o.reflectivity = 0.7f;
  return o;
}

RayHit cast_one(const RayCaster& caster, const Vector3f& origin, const Vector3f& direction,
                float max_range = std::numeric_limits<float>::infinity()) {
  const Ray ray{origin, direction.normalized(), max_range};
  RayHit hit;
  caster.cast(std::span<const Ray>(&ray, 1), std::span<RayHit>(&hit, 1));
  return hit;
}

TEST(EmbreeCaster, VerticalRayHitsFlatSeabedAtItsDepth) {
  const auto caster = make_embree_caster(flat_world(30.0));
  // Inside a cell, on a node and on a cell edge (a watertight seabed lets no ray through).
  for (const Vector3f& origin : {Vector3f(0.3f, 0.7f, 10.0f), Vector3f(0, 0, 10), Vector3f(2.5f, 3.0f, 10.0f)}) {
    const RayHit h = cast_one(*caster, origin, Vector3f::UnitZ());
    ASSERT_EQ(h.kind, HitKind::kSeabed);
    EXPECT_NEAR(h.range_m, 20.0f, 1e-4f);
    EXPECT_NEAR((h.normal - Vector3f(0, 0, -1)).norm(), 0.0f, 1e-6f);
    EXPECT_FLOAT_EQ(h.reflectivity, 0.1f);
  }
  // A dense fan crossing thousands of shared cell edges and diagonals: every ray hits.
  std::vector<Ray> fan;
  for (int i = 0; i < 20000; ++i) {
    const float az = 0.00031f * i, el = 0.9f * static_cast<float>(i % 200) / 200.0f;
    fan.push_back({Vector3f(0.5f * (i % 7), 0, 10), Vector3f(std::sin(el) * std::cos(az), std::sin(el) * std::sin(az), std::cos(el))});
  }
  std::vector<RayHit> fan_hits(fan.size());
  caster->cast(fan, fan_hits);
  EXPECT_EQ(std::count_if(fan_hits.begin(), fan_hits.end(), [](const RayHit& h) { return h.kind == HitKind::kSeabed; }),
            static_cast<long>(fan.size()));
  // Slant 60 deg from vertical: range = 20 / cos 60 = 40; normal still up (facing the ray).
  const float a = static_cast<float>(std::numbers::pi / 3);
  const RayHit slant = cast_one(*caster, Vector3f(0, 0, 10), Vector3f(std::sin(a), 0, std::cos(a)));
  EXPECT_NEAR(slant.range_m, 40.0f, 1e-3f);
  EXPECT_LT(slant.normal.dot(Vector3f(std::sin(a), 0, std::cos(a))), 0.0f);
  // Beyond max range, or off the grid: nothing.
  EXPECT_EQ(cast_one(*caster, Vector3f(0, 0, 10), Vector3f::UnitZ(), 15.0f).kind, HitKind::kNone);
  EXPECT_EQ(cast_one(*caster, Vector3f(80, 0, 10), Vector3f::UnitZ()).kind, HitKind::kNone);
}

TEST(EmbreeCaster, SeabedReflectivityIsTheBackscatterAtTheHit) {
  World w = flat_world(30.0);
  // Backscatter 0.2 on the node row east = +10, 0.1 elsewhere: halfway to it, bilinear 0.15.
  for (std::size_t c = 0; c < w.seabed.columns; ++c) w.seabed.backscatter[w.seabed.index(60, c)] = 0.2f;
  const auto caster = make_embree_caster(w);
  EXPECT_NEAR(cast_one(*caster, Vector3f(0, 10, 5), Vector3f::UnitZ()).reflectivity, 0.2f, 1e-6f);
  EXPECT_NEAR(cast_one(*caster, Vector3f(0, 9.5f, 5), Vector3f::UnitZ()).reflectivity, 0.15f, 1e-6f);
}

TEST(EmbreeCaster, RayTowardUnitSphereTenMetresAwayHitsAtNine) {
  World w = flat_world(30.0);
  w.objects.push_back(make_object(42, make_sphere_mesh(1.0), Vector3d(0, 0, 10)));
  const auto caster = make_embree_caster(w);
  // The 32-segment sphere is inscribed: a face point lies at most r (1 - cos^2(pi / 32)) = 0.0096 m inside.
  const RayHit h = cast_one(*caster, Vector3f(-10, 0, 10), Vector3f::UnitX());
  ASSERT_EQ(h.kind, HitKind::kObject);
  EXPECT_EQ(h.target, 42u);
  EXPECT_FLOAT_EQ(h.reflectivity, 0.7f);
  EXPECT_GE(h.range_m, 9.0f - 1e-4f);
  EXPECT_LE(h.range_m, 9.0f + 0.0096f);
  // The ray meets a vertex: the facets there tilt pi / 32 in latitude and in longitude (sqrt 2 pi / 32 = 0.139).
  EXPECT_GT(h.normal.dot(Vector3f(-1, 0, 0)), std::cos(0.14f));
  // Off-centre by half a radius: 10 - sqrt(1 - 0.25).
  const RayHit off = cast_one(*caster, Vector3f(-10, 0.5f, 10), Vector3f::UnitX());
  EXPECT_NEAR(off.range_m, 10.0f - std::sqrt(0.75f), 0.0096f);
  // Past the sphere's silhouette: the ray runs on (and leaves the grid).
  EXPECT_NE(cast_one(*caster, Vector3f(-10, 1.05f, 10), Vector3f::UnitX()).kind, HitKind::kObject);
}

TEST(EmbreeCaster, InstanceNormalsAreRotatedIntoTheWorld) {
  World w = flat_world(30.0);
  WorldObject box = make_object(7, make_box_mesh(Vector3d(4, 2, 2)), Vector3d(0, 0, 10));
  box.orientation = Eigen::AngleAxisd(std::numbers::pi / 2, Vector3d::UnitZ());  // long side now east
  w.objects.push_back(box);
  const auto caster = make_embree_caster(w);
  const RayHit h = cast_one(*caster, Vector3f(-10, 0, 10), Vector3f::UnitX());
  ASSERT_EQ(h.kind, HitKind::kObject);
  EXPECT_NEAR(h.range_m, 9.0f, 1e-4f);  // half the 2 m side, not half the 4 m one
  EXPECT_NEAR((h.normal - Vector3f(-1, 0, 0)).norm(), 0.0f, 1e-5f);
  const RayHit e = cast_one(*caster, Vector3f(0, -10, 10), Vector3f::UnitY());
  EXPECT_NEAR(e.range_m, 8.0f, 1e-4f);
  EXPECT_NEAR((e.normal - Vector3f(0, -1, 0)).norm(), 0.0f, 1e-5f);
}

TEST(EmbreeCaster, DriftingObjectMovesAfterSetTime) {
  World w = flat_world(30.0);
  WorldObject o = make_object(3, make_box_mesh(Vector3d(2, 2, 2)), Vector3d(0, 0, 20));
  o.velocity_mps = Vector3d(0.5, 0, 0);
  w.objects.push_back(o);
  w.objects.push_back(make_object(4, make_box_mesh(Vector3d(2, 2, 2)), Vector3d(0, 20, 20)));  // fixed
  const auto caster = make_embree_caster(w);
  const Vector3f above_t10(5, 0, 10);  // where the drifting box is at t = 10 s
  EXPECT_EQ(cast_one(*caster, above_t10, Vector3f::UnitZ()).kind, HitKind::kSeabed);
  caster->set_time(10.0);
  const RayHit h = cast_one(*caster, above_t10, Vector3f::UnitZ());
  ASSERT_EQ(h.kind, HitKind::kObject);
  EXPECT_EQ(h.target, 3u);
  EXPECT_NEAR(h.range_m, 9.0f, 1e-4f);  // top face at z = 19
  EXPECT_EQ(cast_one(*caster, Vector3f(0, 0, 10), Vector3f::UnitZ()).kind, HitKind::kSeabed);
  EXPECT_EQ(cast_one(*caster, Vector3f(0, 20, 10), Vector3f::UnitZ()).target, 4u);  // the fixed one stayed
  caster->set_time(0.0);
  EXPECT_EQ(cast_one(*caster, Vector3f(0, 0, 10), Vector3f::UnitZ()).target, 3u);
}

TEST(EmbreeCaster, SurfaceIsHitFromBelowOnly) {
  const auto caster = make_embree_caster(flat_world(30.0));
  const RayHit up = cast_one(*caster, Vector3f(0, 0, 10), -Vector3f::UnitZ());
  ASSERT_EQ(up.kind, HitKind::kSurface);
  EXPECT_FLOAT_EQ(up.range_m, 10.0f);
  EXPECT_EQ(up.normal, Vector3f(0, 0, 1));
  EXPECT_FLOAT_EQ(up.reflectivity, kSurfaceReflectivity);
  const float a = static_cast<float>(std::numbers::pi / 4);
  EXPECT_NEAR(cast_one(*caster, Vector3f(0, 0, 10), Vector3f(std::sin(a), 0, -std::cos(a))).range_m,
              10.0f * std::sqrt(2.0f), 1e-4f);
  EXPECT_EQ(cast_one(*caster, Vector3f(0, 0, 10), -Vector3f::UnitZ(), 5.0f).kind, HitKind::kNone);
  EXPECT_EQ(cast_one(*caster, Vector3f(0, 0, -5), -Vector3f::UnitZ()).kind, HitKind::kNone);  // above the water
}

TEST(EmbreeCaster, ObjectShadowsTheSeabedBehindIt) {
  World w = flat_world(30.0);
  w.objects.push_back(make_object(9, make_box_mesh(Vector3d(2, 2, 2)), Vector3d(10, 0, 29)));  // on the seabed
  const auto caster = make_embree_caster(w);
  // A grazing ray from 25 m depth toward the seabed point just behind the box (north of it); it meets the
  // box's south face x = 9 at z = 25 + 5 * 9 / 12.5 = 28.6.
  const Vector3f origin(0, 0, 25);
  const Vector3f behind(12.5f, 0, 30);
  const RayHit h = cast_one(*caster, origin, behind - origin);
  EXPECT_EQ(h.kind, HitKind::kObject);
  EXPECT_NEAR(h.range_m, std::hypot(9.0f, 3.6f), 1e-4f);
  EXPECT_NEAR((h.normal - Vector3f(-1, 0, 0)).norm(), 0.0f, 1e-5f);
  // The same seabed point seen from straight above is seabed.
  EXPECT_EQ(cast_one(*caster, Vector3f(12.5f, 0, 10), Vector3f::UnitZ()).kind, HitKind::kSeabed);
}

TEST(EmbreeCaster, StructuresAreHitWithTheirIndex) {
  World w = flat_world(30.0);
  SternOptions o;
  for (auto& part : make_stern_parts(o)) w.structures.push_back({part.part, std::move(part.mesh), 0.9f});
  const auto caster = make_embree_caster(w);
  // From starboard across the middle of the shaft: hits its surface at y = shaft radius (32 segments:
  // within r (1 - cos(pi / 32)) = 1.5 mm).
  const float zs = static_cast<float>(o.shaft_depth_m()), x = static_cast<float>(-o.shaft_length_m / 2);
  const RayHit h = cast_one(*caster, Vector3f(x, 20, zs), -Vector3f::UnitY());
  ASSERT_EQ(h.kind, HitKind::kStructure);
  EXPECT_EQ(w.structures[h.target].name, "shaft");
  EXPECT_NEAR(h.range_m, 20.0f - o.shaft_diameter_m / 2, 2e-3f);
  EXPECT_FLOAT_EQ(h.reflectivity, 0.9f);
  // Straight up under the hull's forward end: the keel at the draft.
  const RayHit keel = cast_one(*caster, Vector3f(static_cast<float>(o.hull_length_m) - 0.5f, 0, 25), -Vector3f::UnitZ());
  ASSERT_EQ(keel.kind, HitKind::kStructure);
  EXPECT_EQ(w.structures[keel.target].name, "hull");
  EXPECT_NEAR(keel.range_m, 25.0f - o.draft_m, 0.05f);
}

TEST(EmbreeCaster, ParallelCastsAgreeWithASerialCast) {
  World w = flat_world(30.0);
  w.objects.push_back(make_object(1, make_sphere_mesh(2.0), Vector3d(3, 3, 25)));
  const auto caster = make_embree_caster(w);
  std::vector<Ray> rays;
  for (int i = 0; i < 1000; ++i) {
    const float a = 0.002f * i;
    rays.push_back({Vector3f(0, 0, 10), Vector3f(std::sin(a), std::sin(a), 1.0f).normalized()});
  }
  std::vector<RayHit> serial(rays.size()), a(rays.size()), b(rays.size());
  caster->cast(rays, serial);
  std::thread ta([&] { caster->cast(rays, a); }), tb([&] { caster->cast(rays, b); });
  ta.join();
  tb.join();
  int objects = 0;
  for (std::size_t i = 0; i < rays.size(); ++i) {
    EXPECT_EQ(a[i].range_m, serial[i].range_m);
    EXPECT_EQ(b[i].kind, serial[i].kind);
    objects += serial[i].kind == HitKind::kObject;
  }
  EXPECT_GT(objects, 10);
  EXPECT_LT(objects, 1000);
}

TEST(EmbreeCaster, ScenarioWorldIsCastWhereWorldgenPutIt) {
  const nlohmann::json j = parse_scenario_json(R"({"seabed": {"extent_m": [60, 60], "cell_m": 0.5, "depth_m": 30,
      "ripples": {"wavelength_m": 6, "height_m": 0.5}, "roughness": {"amplitude_m": 0.3}},
      "current_mps": [0.1, 0, 0],
      "objects": [{"id": 5, "shape": "sphere", "radius_m": 1, "position_m": [10, 10, 15], "drift": true}]})", "s.json");
  Config c(j, "s.json", "world");
  const World w = build_world(c, 3, ".");
  const auto caster = make_embree_caster(w);
  // On the nodes the triangulated seabed is exactly the grid's depth.
  for (const auto& [n, e] : std::vector<std::pair<float, float>>{{0, 0}, {-12.5f, 7}, {20, -3.5f}}) {
    const RayHit h = cast_one(*caster, Vector3f(n, e, 5), Vector3f::UnitZ());
    ASSERT_EQ(h.kind, HitKind::kSeabed);
    EXPECT_NEAR(h.range_m, w.seabed.depth_at(n, e) - 5, 1e-4);
  }
  // The drifting sphere: 100 s at 0.1 m/s north puts its top (z = 14) under (20, 10).
  caster->set_time(100.0);
  const RayHit top = cast_one(*caster, Vector3f(20, 10, 4), Vector3f::UnitZ());
  ASSERT_EQ(top.kind, HitKind::kObject);
  EXPECT_EQ(top.target, 5u);
  EXPECT_NEAR(top.range_m, 10.0f, 1e-4f);  // the pole is a vertex: exact
}

TEST(EmbreeCaster, DtcHullIsHitWhereItsBoundingBoxSays) {
  AUVKIT_REQUIRE_SHARED(gz, "meshes/dtc_hull_scaled.stl.gz");
  testing::TempDir dir;
  const auto stl = dir / "dtc.stl";
  const auto r = testing::run_command("gzip -dc " + testing::shell_quote(gz.string()) + " > " + testing::shell_quote(stl.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  World w = flat_world(30.0);
  w.structures.push_back({"dtc", eval::load_mesh(stl.string()), 0.8f});
  ASSERT_EQ(w.structures[0].mesh.triangles.size(), 116062u);
  Vector3d lo = w.structures[0].mesh.vertices_m.front(), hi = lo;
  for (const auto& v : w.structures[0].mesh.vertices_m) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const auto caster = make_embree_caster(w);
  // Across the parallel midbody at mid-height: the side is at the bounding box's y extremes.
  const Vector3f mid = ((lo + hi) / 2).cast<float>();
  const RayHit side = cast_one(*caster, Vector3f(mid.x(), static_cast<float>(lo.y()) - 5, mid.z()), Vector3f::UnitY());
  ASSERT_EQ(side.kind, HitKind::kStructure);
  EXPECT_NEAR(side.range_m, 5.0f, 0.01f * static_cast<float>(hi.y() - lo.y()));
  // From below at mid-length: the flat bottom at the bounding box's z extreme facing the ray.
  const RayHit bottom = cast_one(*caster, Vector3f(mid.x(), mid.y(), static_cast<float>(hi.z()) + 2), -Vector3f::UnitZ());
  ASSERT_EQ(bottom.kind, HitKind::kStructure);
  EXPECT_NEAR(bottom.range_m, 2.0f, 0.01f * static_cast<float>(hi.z() - lo.z()));
}

}  // namespace
}  // namespace auvkit::sim
