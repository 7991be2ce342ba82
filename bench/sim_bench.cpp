// sim_bench: Google Benchmark of the ray casting behind auv-sim's sonars, the Embree caster
// (sim/embree/embree_caster.h) beside the peer in the same binary, auvkit's own BVH
// eval::MeshTree::first_hit (eval/mesh_tree.h), over the same seabed triangles:
//
//   Cast/<caster>/sidescan   a side-scan ping: 2 x 2000 rays in the across-track plane, 90 % spaced evenly
//                            in slant range over a flat bottom at the altitude, the rest from the top of
//                            the beam (30 deg above the horizontal) down to that fan, 60 m range
//   Cast/<caster>/fls        an Oculus-M750d-like FLS ping: 256 beams over 130 deg x 16 rays over the 20 deg
//                            vertical aperture x 2 rays per beam width, boresight 15 deg down, 80 m range
//
// The seabed is that of bench/scenarios/lawnmower_1h.json (560 m x 880 m, 1 m cells, ripples, rocks,
// roughness: ~985 k triangles, the same two triangles per cell as the Embree caster). Pings are cast from
// 64 poses 8 m above the bottom, spread over the survey area with headings 37 deg apart, cycled, so that
// neither caster sees one fan over and over from a warm cache. The rays are made before timing; for
// MeshTree they are given as doubles (its interface) and cast one by one, for Embree as one span (its
// cast() traces batches of 64 through rtcIntersect1M, and also returns normal and backscatter).
//
// Before anything is timed both casters cast every ping once and their hits are compared (hit or miss,
// range within 5 cm: Embree works in float); the benchmark aborts if more than 0.1 % of the rays disagree.
//
// Counters: rays_per_s (per CPU second of the benchmark thread: the machine is shared), pings_per_s,
// hit_fraction. One core: Embree's BVH build may use threads, but it happens before timing.
//
//   sim_bench [google benchmark flags]     (scripts/bench_sim.sh runs it; docs/benchmarks.md)
#include <benchmark/benchmark.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/mesh.h"
#include "eval/mesh_tree.h"
#include "sim/config.h"
#include "sim/embree/embree_caster.h"
#include "sim/raycast.h"
#include "sim/world.h"
#include "sim/worldgen/worldgen.h"

using namespace auvkit;

namespace {

constexpr double kDeg = M_PI / 180.0;
constexpr double kAltitudeM = 8.0;
constexpr int kPoses = 64;

// The seabed of bench/scenarios/lawnmower_1h.json (keep the two in step).
constexpr const char* kSeabedJson = R"({
  "extent_m": [560, 880], "cell_m": 1, "depth_m": 40, "gradient": [0.005, -0.002],
  "ripples": {"wavelength_m": 6, "height_m": 0.15, "crest_direction_deg": 60},
  "rocks": {"count": 60, "radius_m": [0.3, 1.2]},
  "roughness": {"amplitude_m": 0.3, "wavelength_m": 40, "octaves": 4},
  "sediment": {"fractions": {"sand": 0.6, "mud": 0.25, "gravel": 0.15}, "patch_size_m": 40}
})";

// Two triangles per cell, vertices at the nodes: the Embree caster's seabed mesh.
eval::TriangleMesh seabed_mesh(const sim::Seabed& s) {
  eval::TriangleMesh mesh;
  mesh.vertices_m.resize(s.rows * s.columns);
  for (std::size_t r = 0; r < s.rows; ++r) {
    for (std::size_t c = 0; c < s.columns; ++c) {
      mesh.vertices_m[s.index(r, c)] = Eigen::Vector3d(s.origin_north_m + static_cast<double>(c) * s.cell_m,
                                                       s.origin_east_m + static_cast<double>(r) * s.cell_m,
                                                       s.depth_m[s.index(r, c)]);
    }
  }
  mesh.triangles.reserve(2 * (s.rows - 1) * (s.columns - 1));
  for (std::size_t r = 0; r + 1 < s.rows; ++r) {
    for (std::size_t c = 0; c + 1 < s.columns; ++c) {
      const auto a = static_cast<uint32_t>(s.index(r, c)), b = static_cast<uint32_t>(s.index(r, c + 1));
      const auto d = static_cast<uint32_t>(s.index(r + 1, c)), e = static_cast<uint32_t>(s.index(r + 1, c + 1));
      mesh.triangles.push_back({a, b, e});
      mesh.triangles.push_back({a, e, d});
    }
  }
  return mesh;
}

// Ray directions in the sonar frame (x forward, y starboard, z down).
std::vector<Eigen::Vector3d> sidescan_fan() {
  constexpr int kPerSide = 2000;
  constexpr double kRangeM = 60.0;
  constexpr int kTop = kPerSide / 10;
  const double top = -30.0 * kDeg, even_top = std::asin(kAltitudeM / kRangeM);
  std::vector<double> depression;
  for (int i = 0; i < kTop; ++i) depression.push_back(top + (even_top - top) * i / kTop);
  const int even = kPerSide - kTop;
  for (int i = 0; i < even; ++i) {
    const double r = kRangeM - (kRangeM - kAltitudeM) * i / even;  // slant range, far to near
    depression.push_back(std::asin(std::min(kAltitudeM / r, 1.0)));
  }
  std::vector<Eigen::Vector3d> dirs;
  for (double side : {-1.0, 1.0}) {
    for (double dep : depression) dirs.emplace_back(0.0, side * std::cos(dep), std::sin(dep));
  }
  return dirs;
}

std::vector<Eigen::Vector3d> fls_fan() {
  constexpr int kBeams = 256, kVertical = 16, kHorizontal = 2;
  const double fov = 130.0 * kDeg, aperture = 20.0 * kDeg, tilt = 15.0 * kDeg;
  const double beam = fov / kBeams;
  std::vector<Eigen::Vector3d> dirs;
  for (int b = 0; b < kBeams; ++b) {
    for (int v = 0; v < kVertical; ++v) {
      const double phi = tilt + ((v + 0.5) / kVertical - 0.5) * aperture;  // below the horizontal
      for (int h = 0; h < kHorizontal; ++h) {
        const double theta = -fov / 2 + (b + (h + 0.5) / kHorizontal) * beam;
        dirs.emplace_back(std::cos(phi) * std::cos(theta), std::cos(phi) * std::sin(theta), std::sin(phi));
      }
    }
  }
  return dirs;
}

struct Ping {
  std::vector<sim::Ray> rays;
  std::vector<Eigen::Vector3d> origin_m, direction;  // the same rays in doubles, for MeshTree
  double max_range_m = 0.0;
};

struct Fixture {
  sim::World world;
  std::unique_ptr<sim::RayCaster> embree;
  std::unique_ptr<eval::MeshTree> tree;
  std::vector<Ping> sidescan, fls;

  Fixture() {
    const nlohmann::json seabed_json = nlohmann::json::parse(kSeabedJson);
    sim::Config config(seabed_json, "sim_bench", "world.seabed");
    world.seabed = sim::build_seabed(config, 1, ".");
    embree = sim::make_embree_caster(world);
    tree = std::make_unique<eval::MeshTree>(seabed_mesh(world.seabed));
    sidescan = pings(sidescan_fan(), 60.0);
    fls = pings(fls_fan(), 80.0);
    check("sidescan", sidescan);
    check("fls", fls);
  }

  // kPoses vehicle poses over the survey area of lawnmower_1h.json, 8 m above the bottom.
  std::vector<Ping> pings(const std::vector<Eigen::Vector3d>& fan, double max_range_m) const {
    std::vector<Ping> out(kPoses);
    for (int k = 0; k < kPoses; ++k) {
      const double north = -200.0 + 400.0 * ((k * 13) % kPoses) / kPoses;
      const double east = -350.0 + 700.0 * ((k * 29) % kPoses) / kPoses;
      const Eigen::Vector3d origin(north, east, world.seabed.depth_at(north, east) - kAltitudeM);
      const Eigen::Matrix3d R = Eigen::AngleAxisd(k * 37.0 * kDeg, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      Ping& p = out[k];
      p.max_range_m = max_range_m;
      for (const Eigen::Vector3d& d_sonar : fan) {
        const Eigen::Vector3d d = (R * d_sonar).normalized();
        sim::Ray ray;
        ray.origin_m = origin.cast<float>();
        ray.direction = d.cast<float>();
        ray.max_range_m = static_cast<float>(max_range_m);
        p.rays.push_back(ray);
        p.origin_m.push_back(origin);
        p.direction.push_back(d);
      }
    }
    return out;
  }

  void check(const char* name, const std::vector<Ping>& pings) const {
    std::size_t rays = 0, disagree = 0;
    for (const Ping& p : pings) {
      std::vector<sim::RayHit> hits(p.rays.size());
      embree->cast(p.rays, hits);
      for (std::size_t i = 0; i < p.rays.size(); ++i) {
        const auto h = tree->first_hit(p.origin_m[i], p.direction[i], p.max_range_m);
        const bool embree_hit = hits[i].kind == sim::HitKind::kSeabed;
        if (embree_hit != h.found() || (h.found() && std::abs(hits[i].range_m - h.distance_m) > 0.05)) ++disagree;
        ++rays;
      }
    }
    if (disagree * 1000 > rays) {
      std::fprintf(stderr, "sim_bench: %s: Embree and MeshTree disagree on %zu of %zu rays\n", name, disagree, rays);
      std::exit(1);
    }
    std::fprintf(stderr, "sim_bench: %s: %zu rays checked, %zu disagree (hit/miss or range > 5 cm)\n", name, rays,
                 disagree);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

void set_counters(benchmark::State& state, std::size_t rays, std::size_t hits) {
  state.counters["rays_per_s"] =
      benchmark::Counter(static_cast<double>(rays), benchmark::Counter::kIsRate, benchmark::Counter::kIs1000);
  state.counters["pings_per_s"] = benchmark::Counter(static_cast<double>(state.iterations()),
                                                     benchmark::Counter::kIsRate);
  state.counters["hit_fraction"] = rays ? static_cast<double>(hits) / static_cast<double>(rays) : 0.0;
}

void cast_embree(benchmark::State& state, const std::vector<Ping> Fixture::*which) {
  const Fixture& f = fixture();
  const std::vector<Ping>& pings = f.*which;
  std::vector<sim::RayHit> hits(pings[0].rays.size());
  std::size_t k = 0, rays = 0, hit_count = 0;
  for (auto _ : state) {
    const Ping& p = pings[k++ % pings.size()];
    f.embree->cast(p.rays, hits);
    for (const sim::RayHit& h : hits) hit_count += h.hit();
    rays += p.rays.size();
    benchmark::DoNotOptimize(hits.data());
  }
  set_counters(state, rays, hit_count);
}

void cast_mesh_tree(benchmark::State& state, const std::vector<Ping> Fixture::*which) {
  const Fixture& f = fixture();
  const std::vector<Ping>& pings = f.*which;
  std::size_t k = 0, rays = 0, hit_count = 0;
  for (auto _ : state) {
    const Ping& p = pings[k++ % pings.size()];
    for (std::size_t i = 0; i < p.rays.size(); ++i) {
      const auto h = f.tree->first_hit(p.origin_m[i], p.direction[i], p.max_range_m);
      hit_count += h.found();
      benchmark::DoNotOptimize(h.distance_m);
    }
    rays += p.rays.size();
  }
  set_counters(state, rays, hit_count);
}

BENCHMARK_CAPTURE(cast_embree, sidescan, &Fixture::sidescan)->Name("Cast/Embree/sidescan")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(cast_mesh_tree, sidescan, &Fixture::sidescan)->Name("Cast/MeshTree/sidescan")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(cast_embree, fls, &Fixture::fls)->Name("Cast/Embree/fls")->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(cast_mesh_tree, fls, &Fixture::fls)->Name("Cast/MeshTree/fls")->Unit(benchmark::kMillisecond);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 2;
  fixture();  // build both structures and check them against each other before timing
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
