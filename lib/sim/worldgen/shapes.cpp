#include "sim/worldgen/shapes.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <optional>

namespace auvkit::sim {
namespace {

using eval::TriangleMesh;
using Eigen::Vector3d;
constexpr double kPi = std::numbers::pi;

// Signed volume by the divergence theorem, V = sum over triangles of a . (b x c) / 6: positive when the
// triangles are counter-clockwise seen from outside.
double signed_volume(const TriangleMesh& m) {
  double v = 0.0;
  for (const auto& t : m.triangles) {
    v += m.vertices_m[t[0]].dot(m.vertices_m[t[1]].cross(m.vertices_m[t[2]]));
  }
  return v / 6.0;
}

// A closed tube through `rings` (each a closed loop of the same number of points), its ends closed by a
// fan around start_cap / end_cap (default: the ring's centroid, which must see the whole ring: convex
// rings). The winding is consistent by construction and turned outward by the sign of the volume.
TriangleMesh loft(const std::vector<std::vector<Vector3d>>& rings, std::optional<Vector3d> start_cap = {},
                  std::optional<Vector3d> end_cap = {}) {
  TriangleMesh m;
  const auto n_rings = static_cast<uint32_t>(rings.size());
  const auto k = static_cast<uint32_t>(rings.front().size());
  for (const auto& ring : rings) m.vertices_m.insert(m.vertices_m.end(), ring.begin(), ring.end());
  auto at = [k](uint32_t ring, uint32_t j) { return ring * k + (j % k); };
  for (uint32_t i = 0; i + 1 < n_rings; ++i) {
    for (uint32_t j = 0; j < k; ++j) {
      m.triangles.push_back({at(i, j), at(i, j + 1), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i + 1, j)});
    }
  }
  auto centroid = [](const std::vector<Vector3d>& ring) {
    Vector3d c = Vector3d::Zero();
    for (const auto& p : ring) c += p;
    return Vector3d(c / static_cast<double>(ring.size()));
  };
  const auto c0 = static_cast<uint32_t>(m.vertices_m.size());
  m.vertices_m.push_back(start_cap.value_or(centroid(rings.front())));
  const auto c1 = static_cast<uint32_t>(m.vertices_m.size());
  m.vertices_m.push_back(end_cap.value_or(centroid(rings.back())));
  for (uint32_t j = 0; j < k; ++j) {
    // Each cap runs its ring's edges opposite to the adjacent quads, so every edge is used twice, once
    // each way.
    m.triangles.push_back({c0, at(0, j + 1), at(0, j)});
    m.triangles.push_back({c1, at(n_rings - 1, j), at(n_rings - 1, j + 1)});
  }
  if (signed_volume(m) < 0.0) {
    for (auto& t : m.triangles) std::swap(t[1], t[2]);
  }
  return m;
}

// Superellipse |y / a|^n + |z / b|^n = 1 point at parameter phi: z below (positive, down) uses depth
// `below`, above uses `above`.
Vector3d superellipse(double x, double half_beam, double above, double below, double n, double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  const double y = half_beam * std::copysign(std::pow(std::fabs(c), 2.0 / n), c);
  const double z = (s >= 0 ? below : -above) * std::pow(std::fabs(s), 2.0 / n);
  return {x, y, z};
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3 - 2 * t);
}

}  // namespace

void append_mesh(TriangleMesh& mesh, const TriangleMesh& part) {
  const auto base = static_cast<uint32_t>(mesh.vertices_m.size());
  mesh.vertices_m.insert(mesh.vertices_m.end(), part.vertices_m.begin(), part.vertices_m.end());
  for (const auto& t : part.triangles) mesh.triangles.push_back({t[0] + base, t[1] + base, t[2] + base});
}

TriangleMesh make_sphere_mesh(double radius_m, int segments) {
  const int rings = std::max(2, segments / 2);
  std::vector<std::vector<Vector3d>> loops;
  for (int i = 1; i < rings; ++i) {
    const double theta = kPi * i / rings;
    std::vector<Vector3d> loop;
    for (int j = 0; j < segments; ++j) {
      const double phi = 2 * kPi * j / segments;
      loop.emplace_back(radius_m * std::sin(theta) * std::cos(phi), radius_m * std::sin(theta) * std::sin(phi),
                        radius_m * std::cos(theta));
    }
    loops.push_back(std::move(loop));
  }
  return loft(loops, Vector3d(0, 0, radius_m), Vector3d(0, 0, -radius_m));
}

TriangleMesh make_cylinder_mesh(double radius_m, double length_m, int segments) {
  std::vector<std::vector<Vector3d>> loops(2);
  for (int j = 0; j < segments; ++j) {
    const double phi = 2 * kPi * j / segments;
    for (int e = 0; e < 2; ++e) {
      loops[e].emplace_back((e == 0 ? -0.5 : 0.5) * length_m, radius_m * std::cos(phi), radius_m * std::sin(phi));
    }
  }
  return loft(loops);
}

void append_box(TriangleMesh& mesh, const Vector3d& size_m, const Vector3d& centre_m, const Eigen::Matrix3d& R) {
  const Vector3d h = size_m / 2;
  std::vector<std::vector<Vector3d>> loops(2);
  const double yz[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
  for (int e = 0; e < 2; ++e) {
    for (const auto& c : yz) loops[e].push_back(centre_m + R * Vector3d((e == 0 ? -1 : 1) * h.x(), c[0] * h.y(), c[1] * h.z()));
  }
  append_mesh(mesh, loft(loops));
}

TriangleMesh make_box_mesh(const Vector3d& size_m) {
  TriangleMesh m;
  append_box(m, size_m, Vector3d::Zero());
  return m;
}

Vector3d mesh_extent(const TriangleMesh& mesh) {
  if (mesh.vertices_m.empty()) return Vector3d::Zero();
  Vector3d lo = mesh.vertices_m.front(), hi = lo;
  for (const auto& v : mesh.vertices_m) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  return hi - lo;
}

Vector3d centre_mesh(TriangleMesh& mesh) {
  if (mesh.vertices_m.empty()) return Vector3d::Zero();
  Vector3d lo = mesh.vertices_m.front(), hi = lo;
  for (const auto& v : mesh.vertices_m) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const Vector3d shift = -(lo + hi) / 2;
  for (auto& v : mesh.vertices_m) v += shift;
  return shift;
}

TriangleMesh make_debris_mesh(const Vector3d& extent_m, Rng& rng) {
  TriangleMesh m;
  const int pieces = 5 + static_cast<int>(rng.below(8));
  for (int i = 0; i < pieces; ++i) {
    const bool plate = rng.bernoulli(0.5);
    const Vector3d size(rng.uniform(0.15, 0.45) * extent_m.x(), rng.uniform(0.15, 0.45) * extent_m.y(),
                        plate ? rng.uniform(0.03, 0.08) * extent_m.z() + 0.01 : rng.uniform(0.2, 0.6) * extent_m.z());
    const double yaw = rng.uniform(0, 2 * kPi);
    const double tilt = plate ? rng.uniform(-0.3, 0.3) : 0.0;
    const Eigen::Matrix3d R = (Eigen::AngleAxisd(yaw, Vector3d::UnitZ()) * Eigen::AngleAxisd(tilt, Vector3d::UnitX()))
                                  .toRotationMatrix();
    // Inside the footprint, resting on the region's floor (z = +extent.z / 2, z down).
    const Vector3d centre(rng.uniform(-0.35, 0.35) * extent_m.x(), rng.uniform(-0.35, 0.35) * extent_m.y(),
                          extent_m.z() / 2 - size.z() / 2);
    append_box(m, size, centre, R);
  }
  centre_mesh(m);
  return m;
}

TriangleMesh make_wreck_mesh(const Vector3d& size_m) {
  const double length = size_m.x(), beam = size_m.y(), depth = size_m.z();
  const double deckhouse_height = 0.25 * depth;
  const double hull_depth = depth - deckhouse_height;  // keel to deck
  constexpr int kStations = 24, kAround = 32;
  std::vector<std::vector<Vector3d>> loops;
  for (int i = 0; i < kStations; ++i) {
    const double t = 0.97 * i / (kStations - 1);  // stern (0) to just short of the stem
    // Blunt stern, parallel midbody, bow tapering to the stem (half-beam -> 0 at t = 1).
    const double stern = 0.7 + 0.3 * smoothstep(t / 0.2);
    const double bow = std::pow(std::clamp((1.0 - t) / 0.35, 0.0, 1.0), 0.6);
    const double half_beam = std::max(0.02 * beam, beam / 2 * stern * bow);
    // Boxy midship sections (n = 4), sharper toward the bow (n = 2.2); a slight camber on deck.
    const double n = 2.2 + 1.8 * bow;
    std::vector<Vector3d> loop;
    for (int j = 0; j < kAround; ++j) {
      loop.push_back(superellipse(t * length, half_beam, 0.03 * hull_depth, hull_depth, n, 2 * kPi * j / kAround));
    }
    loops.push_back(std::move(loop));
  }
  TriangleMesh m = loft(loops, std::nullopt, Vector3d(length, 0, 0.3 * hull_depth));
  // Deckhouse aft, standing on the deck (slightly sunk into it so there is no gap).
  append_box(m, Vector3d(0.15 * length, 0.6 * beam, deckhouse_height + 0.05 * hull_depth),
             Vector3d(0.15 * length, 0, -(deckhouse_height - 0.05 * hull_depth) / 2));
  centre_mesh(m);
  return m;
}

double SternOptions::shaft_depth_m() const { return draft_m - 0.55 * propeller_diameter_m; }
double SternOptions::propeller_x_m() const { return -shaft_length_m - hub_length_m / 2; }
double SternOptions::rudder_leading_edge_x_m() const { return -shaft_length_m - hub_length_m - rudder_gap_m; }

std::vector<NamedMesh> make_stern_parts(const SternOptions& o) {
  std::vector<NamedMesh> parts;
  const double zs = o.shaft_depth_m();

  // Hull: from the transom (x = 0, narrower and shallower: the cut-up of the stern) to the full section.
  {
    constexpr int kStations = 12, kAround = 48;
    std::vector<std::vector<Vector3d>> loops;
    for (int i = 0; i < kStations; ++i) {
      const double t = static_cast<double>(i) / (kStations - 1);
      const double half_beam = o.beam_m / 2 * (0.6 + 0.4 * smoothstep(t * 1.5));
      const double draft = o.draft_m * (0.72 + 0.28 * smoothstep(t * 1.5));
      std::vector<Vector3d> loop;
      for (int j = 0; j < kAround; ++j) {
        const double phi = 2 * kPi * j / kAround;
        // Vertical sides above the waterline (n = 10), a round bilge below (n = 4).
        const double n = std::sin(phi) >= 0 ? 4.0 : 10.0;
        loop.push_back(superellipse(t * o.hull_length_m, half_beam, o.freeboard_m, draft, n, phi));
      }
      loops.push_back(std::move(loop));
    }
    parts.push_back({"hull", loft(loops)});
  }

  // Shaft: from inside the hull (x = +0.5 m) aft to the hub.
  {
    TriangleMesh shaft = make_cylinder_mesh(o.shaft_diameter_m / 2, o.shaft_length_m + 0.5);
    for (auto& v : shaft.vertices_m) v += Vector3d((0.5 - o.shaft_length_m) / 2, 0, zs);
    parts.push_back({"shaft", std::move(shaft)});
  }

  // Propeller: hub + blades. Blade section at radius r: a thin lens of chord c(r) and thickness t(r) along
  // the helix of pitch P = pitch_ratio * D, i.e. at the angle beta(r) = atan(P / (2 pi r)) from the
  // propeller plane.
  {
    const double x_p = o.propeller_x_m();
    const double radius = o.propeller_diameter_m / 2, hub_r = o.hub_diameter_m / 2;
    const double pitch = o.pitch_ratio * o.propeller_diameter_m;
    TriangleMesh prop = make_cylinder_mesh(hub_r, o.hub_length_m);
    for (auto& v : prop.vertices_m) v += Vector3d(x_p, 0, zs);
    const double max_chord = std::min(0.45 * radius, 1.6 * o.hub_length_m);
    constexpr int kRadial = 10, kSection = 12;
    for (int b = 0; b < o.blades; ++b) {
      const double psi = 2 * kPi * b / o.blades;
      const Vector3d radial(0, std::cos(psi), std::sin(psi));
      const Vector3d tangential(0, -std::sin(psi), std::cos(psi));
      std::vector<std::vector<Vector3d>> loops;
      for (int i = 0; i < kRadial; ++i) {
        const double s = static_cast<double>(i) / (kRadial - 1);
        const double r = 0.8 * hub_r + s * (radius - 0.8 * hub_r);  // root sunk into the hub
        const double chord = max_chord * (0.55 + 0.45 * std::sin(kPi * s)) * (1 - 0.45 * s * s);
        const double thick = o.blade_thickness_m * (1 - 0.6 * s);
        const double beta = std::atan(pitch / (2 * kPi * r));
        const Vector3d along = std::cos(beta) * tangential + std::sin(beta) * Vector3d::UnitX();
        const Vector3d across = -std::sin(beta) * tangential + std::cos(beta) * Vector3d::UnitX();
        const Vector3d centre = Vector3d(x_p, 0, zs) + r * radial;
        std::vector<Vector3d> loop;
        for (int j = 0; j < kSection; ++j) {
          const double a = 2 * kPi * j / kSection;
          loop.push_back(centre + chord / 2 * std::cos(a) * along + thick / 2 * std::sin(a) * across);
        }
        loops.push_back(std::move(loop));
      }
      append_mesh(prop, loft(loops));
    }
    parts.push_back({"propeller", std::move(prop)});
  }

  // Rudder: a NACA 00xx section (closed trailing edge) lofted vertically, centred on the shaft depth:
  //   y_t(xi) = 5 t c (0.2969 sqrt(xi) - 0.1260 xi - 0.3516 xi^2 + 0.2843 xi^3 - 0.1036 xi^4)
  {
    constexpr int kChord = 16;
    const double c = o.rudder_chord_m, t = o.rudder_thickness_ratio, x_le = o.rudder_leading_edge_x_m();
    auto half_thickness = [&](double xi) {
      return 5 * t * c *
             (0.2969 * std::sqrt(xi) - 0.1260 * xi - 0.3516 * xi * xi + 0.2843 * xi * xi * xi -
              0.1036 * xi * xi * xi * xi);
    };
    std::vector<std::vector<Vector3d>> loops;
    for (const double z : {zs - o.rudder_height_m / 2, zs + o.rudder_height_m / 2}) {
      std::vector<Vector3d> loop;
      loop.emplace_back(x_le, 0, z);
      for (int i = 1; i < kChord; ++i) {  // starboard side, leading edge to trailing edge (cosine spacing)
        const double xi = 0.5 * (1 - std::cos(kPi * i / kChord));
        loop.emplace_back(x_le - xi * c, half_thickness(xi), z);
      }
      loop.emplace_back(x_le - c, 0, z);
      for (int i = kChord - 1; i >= 1; --i) {  // port side back to the leading edge
        const double xi = 0.5 * (1 - std::cos(kPi * i / kChord));
        loop.emplace_back(x_le - xi * c, -half_thickness(xi), z);
      }
      loops.push_back(std::move(loop));
    }
    parts.push_back({"rudder", loft(loops)});
  }
  return parts;
}

}  // namespace auvkit::sim
