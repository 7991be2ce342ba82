#include "eval/mesh.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <numeric>
#include <random>
#include <unordered_map>

#include "core/error.h"
#include "eval/mesh_tree.h"

namespace auvkit::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

Eigen::Vector3d closest_point_on_segment(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                         const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (len2 == 0.0) return a;
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return a + t * ab;
}

// A uniform double in [0, 1) from the top 53 bits: the same on every platform, unlike
// std::uniform_real_distribution, whose algorithm the standard leaves open.
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

int find_root(std::vector<uint32_t>& parent, uint32_t x) {
  while (parent[x] != x) {
    parent[x] = parent[parent[x]];
    x = parent[x];
  }
  return static_cast<int>(x);
}

bool degenerate(const std::array<uint32_t, 3>& t) { return t[0] == t[1] || t[1] == t[2] || t[0] == t[2]; }

}  // namespace

// ----- geometry ---------------------------------------------------------------------------------------

double TriangleMesh::area_m2() const {
  double area = 0.0;
  for (const auto& t : triangles) {
    area += 0.5 * (vertices_m[t[1]] - vertices_m[t[0]]).cross(vertices_m[t[2]] - vertices_m[t[0]]).norm();
  }
  return area;
}

void TriangleMesh::validate(const std::string& name) const {
  for (std::size_t v = 0; v < vertices_m.size(); ++v) {
    if (!vertices_m[v].allFinite()) {
      throw core::InputError(name, std::nullopt, "eval.mesh: vertex " + std::to_string(v) + " is not finite");
    }
  }
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (uint32_t k : triangles[i]) {
      if (k >= vertices_m.size()) {
        throw core::InputError(name, std::nullopt,
                               "eval.mesh: triangle " + std::to_string(i) + " uses vertex " +
                                   std::to_string(k) + " of " + std::to_string(vertices_m.size()));
      }
    }
  }
}

Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5 ClosestPtPointTriangle: find the Voronoi region of p
  // among the vertices, edges and face from dot products d1..d6, with barycentric (u, v, w) in the face.
  const Eigen::Vector3d ab = b - a, ac = c - a;
  // A (near-)degenerate triangle has no face region worth the name, and its barycentric denominators
  // vanish: use its edges (the error is at most its width, below 1e-10 of its size).
  const double cross2 = ab.cross(ac).squaredNorm();
  if (!(cross2 > 1e-20 * ab.squaredNorm() * ac.squaredNorm())) {
    const Eigen::Vector3d q1 = closest_point_on_segment(p, a, b);
    const Eigen::Vector3d q2 = closest_point_on_segment(p, b, c);
    const Eigen::Vector3d q3 = closest_point_on_segment(p, a, c);
    const double d1 = (p - q1).squaredNorm(), d2 = (p - q2).squaredNorm(), d3 = (p - q3).squaredNorm();
    return d1 <= d2 && d1 <= d3 ? q1 : (d2 <= d3 ? q2 : q3);
  }
  // Vertex region A.
  const Eigen::Vector3d ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0.0 && d2 <= 0.0) return a;
  // Vertex region B.
  const Eigen::Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0.0 && d4 <= d3) return b;
  // Edge region AB: vc = d1 d4 - d3 d2 is the (scaled) barycentric coordinate of C.
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0) return a + (d1 / (d1 - d3)) * ab;
  // Vertex region C.
  const Eigen::Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0.0 && d5 <= d6) return c;
  // Edge region AC.
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0) return a + (d2 / (d2 - d6)) * ac;
  // Edge region BC.
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0) {
    return b + ((d4 - d3) / ((d4 - d3) + (d5 - d6))) * (c - b);
  }
  // Face region: p projects inside; u = va / (va + vb + vc), v = vb / ..., w = vc / ...
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c) {
  return (p - closest_point_on_triangle(p, a, b, c)).norm();
}

Eigen::Vector3d triangle_normal(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                const Eigen::Vector3d& c) {
  const Eigen::Vector3d n = (b - a).cross(c - a);
  const double len = n.norm();
  return len > 0.0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
}

// ----- sampling ---------------------------------------------------------------------------------------

std::vector<SurfaceSample> sample_surface(const TriangleMesh& mesh, std::size_t count, uint64_t seed) {
  std::vector<double> cdf(mesh.triangles.size());
  double total = 0.0;
  for (std::size_t i = 0; i < mesh.triangles.size(); ++i) {
    const auto& t = mesh.triangles[i];
    total += 0.5 * (mesh.vertices_m[t[1]] - mesh.vertices_m[t[0]])
                       .cross(mesh.vertices_m[t[2]] - mesh.vertices_m[t[0]])
                       .norm();
    cdf[i] = total;
  }
  if (!(total > 0.0)) {
    throw core::InputError("", std::nullopt,
                           "eval.mesh: cannot sample a surface without area (" +
                               std::to_string(mesh.triangles.size()) + " triangles)");
  }
  std::mt19937_64 rng(seed);
  std::vector<SurfaceSample> out;
  out.reserve(count);
  for (std::size_t s = 0; s < count; ++s) {
    // The first triangle whose cumulative area exceeds x: zero-area triangles are never chosen.
    const double x = uniform01(rng) * total;
    const std::size_t i = std::min<std::size_t>(
        static_cast<std::size_t>(std::upper_bound(cdf.begin(), cdf.end(), x) - cdf.begin()), cdf.size() - 1);
    const auto& t = mesh.triangles[i];
    const Eigen::Vector3d &a = mesh.vertices_m[t[0]], &b = mesh.vertices_m[t[1]], &c = mesh.vertices_m[t[2]];
    const double su = std::sqrt(uniform01(rng)), v = uniform01(rng);
    out.push_back({(1.0 - su) * a + su * (1.0 - v) * b + su * v * c, triangle_normal(a, b, c),
                   static_cast<uint32_t>(i)});
  }
  return out;
}

// ----- welding ----------------------------------------------------------------------------------------

TriangleMesh weld_vertices(const TriangleMesh& mesh, double tolerance_m) {
  struct Key {
    int64_t x, y, z;
    bool operator==(const Key&) const = default;
  };
  struct KeyHash {
    std::size_t operator()(const Key& k) const {
      uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
      h ^= static_cast<uint64_t>(k.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
      h ^= static_cast<uint64_t>(k.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
      return static_cast<std::size_t>(h);
    }
  };
  TriangleMesh out;
  std::vector<uint32_t> remap(mesh.vertices_m.size());
  if (tolerance_m <= 0.0) {
    // Exact duplicates: key on the bit patterns (+0 and -0 are the same point, so normalise them).
    std::unordered_map<Key, uint32_t, KeyHash> seen;
    for (std::size_t v = 0; v < mesh.vertices_m.size(); ++v) {
      Key k{};
      Eigen::Vector3d p = mesh.vertices_m[v] + Eigen::Vector3d::Zero();  // -0 + 0 = +0
      std::memcpy(&k.x, &p.x(), 8);
      std::memcpy(&k.y, &p.y(), 8);
      std::memcpy(&k.z, &p.z(), 8);
      auto [it, inserted] = seen.emplace(k, static_cast<uint32_t>(out.vertices_m.size()));
      if (inserted) out.vertices_m.push_back(mesh.vertices_m[v]);
      remap[v] = it->second;
    }
  } else {
    std::unordered_map<Key, std::vector<uint32_t>, KeyHash> grid;
    const double tol2 = tolerance_m * tolerance_m;
    for (std::size_t v = 0; v < mesh.vertices_m.size(); ++v) {
      const Eigen::Vector3d& p = mesh.vertices_m[v];
      const Key c{static_cast<int64_t>(std::floor(p.x() / tolerance_m)),
                  static_cast<int64_t>(std::floor(p.y() / tolerance_m)),
                  static_cast<int64_t>(std::floor(p.z() / tolerance_m))};
      uint32_t found = UINT32_MAX;
      for (int64_t dx = -1; dx <= 1 && found == UINT32_MAX; ++dx) {
        for (int64_t dy = -1; dy <= 1 && found == UINT32_MAX; ++dy) {
          for (int64_t dz = -1; dz <= 1 && found == UINT32_MAX; ++dz) {
            auto it = grid.find({c.x + dx, c.y + dy, c.z + dz});
            if (it == grid.end()) continue;
            for (uint32_t r : it->second) {
              if ((out.vertices_m[r] - p).squaredNorm() <= tol2) {
                found = r;
                break;
              }
            }
          }
        }
      }
      if (found == UINT32_MAX) {
        found = static_cast<uint32_t>(out.vertices_m.size());
        out.vertices_m.push_back(p);
        grid[c].push_back(found);
      }
      remap[v] = found;
    }
  }
  out.triangles.reserve(mesh.triangles.size());
  for (const auto& t : mesh.triangles) out.triangles.push_back({remap[t[0]], remap[t[1]], remap[t[2]]});
  return out;
}

// ----- watertightness ---------------------------------------------------------------------------------

WatertightResult check_watertight(const TriangleMesh& mesh) {
  WatertightResult r;
  r.triangles = mesh.triangles.size();
  struct EdgeUse {
    uint32_t forward = 0;   // traversed low -> high index
    uint32_t backward = 0;  // high -> low
  };
  std::unordered_map<uint64_t, EdgeUse> edges;
  edges.reserve(mesh.triangles.size() * 2);
  const std::size_t nv = mesh.vertices_m.size();
  std::vector<char> used(nv, 0);
  std::vector<uint32_t> parent(nv);
  std::iota(parent.begin(), parent.end(), 0u);
  std::size_t faces = 0;
  for (const auto& t : mesh.triangles) {
    if (degenerate(t)) {
      ++r.degenerate_triangles;
      continue;
    }
    ++faces;
    for (int k = 0; k < 3; ++k) {
      const uint32_t u = t[k], w = t[(k + 1) % 3];
      used[u] = 1;
      const uint64_t key = (static_cast<uint64_t>(std::min(u, w)) << 32) | std::max(u, w);
      EdgeUse& e = edges[key];
      (u < w ? e.forward : e.backward)++;
      const int ru = find_root(parent, u), rw = find_root(parent, w);
      if (ru != rw) parent[static_cast<std::size_t>(ru)] = static_cast<uint32_t>(rw);
    }
  }
  for (std::size_t v = 0; v < nv; ++v) {
    if (!used[v]) {
      ++r.unused_vertices;
      continue;
    }
    ++r.vertices;
    if (find_root(parent, static_cast<uint32_t>(v)) == static_cast<int>(v)) ++r.components;
  }
  r.edges = edges.size();
  for (const auto& [key, e] : edges) {
    const uint32_t n = e.forward + e.backward;
    if (n == 1)
      ++r.boundary_edges;
    else if (n > 2)
      ++r.non_manifold_edges;
    else if (e.forward != 1)
      ++r.misoriented_edges;  // two uses in the same direction
  }
  r.euler_characteristic =
      static_cast<long>(r.vertices) - static_cast<long>(r.edges) + static_cast<long>(faces);
  r.watertight = faces > 0 && r.boundary_edges == 0 && r.non_manifold_edges == 0 && r.misoriented_edges == 0;
  if (r.watertight) {
    // Sum over components of (2 - 2 g_i) = chi. Vertices shared by otherwise separate sheets (a
    // non-manifold vertex) can break the identity: then the genus is left undefined.
    const long twice_genus = 2 * static_cast<long>(r.components) - r.euler_characteristic;
    if (twice_genus >= 0 && twice_genus % 2 == 0) r.genus = twice_genus / 2;
  }
  return r;
}

std::vector<MetricRow> WatertightResult::rows(const std::string& p) const {
  std::vector<MetricRow> rows;
  rows.push_back({p + ".watertight", watertight ? "yes" : "no", {}});
  rows.push_back(count_row(p + ".vertices", vertices));
  rows.push_back(count_row(p + ".triangles", triangles));
  rows.push_back(count_row(p + ".edges", edges));
  rows.push_back(count_row(p + ".boundary_edges", boundary_edges));
  rows.push_back(count_row(p + ".non_manifold_edges", non_manifold_edges));
  rows.push_back(count_row(p + ".misoriented_edges", misoriented_edges));
  rows.push_back(count_row(p + ".degenerate_triangles", degenerate_triangles));
  rows.push_back(count_row(p + ".components", components));
  rows.push_back({p + ".euler_characteristic", std::to_string(euler_characteristic), {}});
  rows.push_back({p + ".genus", genus ? std::to_string(*genus) : "n/a", {}});
  return rows;
}

nlohmann::ordered_json WatertightResult::to_json() const {
  nlohmann::ordered_json j;
  j["watertight"] = watertight;
  j["vertices"] = vertices;
  j["unused_vertices"] = unused_vertices;
  j["triangles"] = triangles;
  j["degenerate_triangles"] = degenerate_triangles;
  j["edges"] = edges;
  j["boundary_edges"] = boundary_edges;
  j["non_manifold_edges"] = non_manifold_edges;
  j["misoriented_edges"] = misoriented_edges;
  j["components"] = components;
  j["euler_characteristic"] = euler_characteristic;
  j["genus"] = genus ? nlohmann::ordered_json(*genus) : nlohmann::ordered_json(nullptr);
  return j;
}

// ----- comparison -------------------------------------------------------------------------------------

void MeshCompareOptions::validate() const {
  if (samples == 0) throw core::UsageError("eval.mesh.samples = 0, must be >= 1");
  if (!(threshold_m > 0.0) || !std::isfinite(threshold_m)) {
    throw core::UsageError("eval.mesh.threshold_m = " + format_value(threshold_m) +
                           ", must be > 0 and finite");
  }
}

namespace {

struct Directed {
  std::vector<double> distances;
  double normal_consistency = kNaN;
  std::size_t within = 0;
};

// Distances from samples of one surface to the other (its tree), |n . n'| at the closest points.
Directed one_way(const std::vector<SurfaceSample>& samples, const MeshTree& tree, const TriangleMesh& target,
                 double threshold_m, unsigned threads) {
  std::vector<Eigen::Vector3d> points;
  points.reserve(samples.size());
  for (const SurfaceSample& s : samples) points.push_back(s.point_m);
  const std::vector<MeshTree::Nearest> hits = tree.nearest_batch(points, threads);
  Directed d;
  d.distances.reserve(samples.size());
  double dot_sum = 0.0;
  std::size_t dots = 0;
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const MeshTree::Nearest& hit = hits[i];
    d.distances.push_back(hit.distance_m);
    d.within += hit.distance_m < threshold_m;
    const auto& t = target.triangles[hit.triangle];
    const Eigen::Vector3d n =
        triangle_normal(target.vertices_m[t[0]], target.vertices_m[t[1]], target.vertices_m[t[2]]);
    if (n.isZero() || samples[i].normal.isZero()) continue;
    dot_sum += std::abs(n.dot(samples[i].normal));
    ++dots;
  }
  if (dots > 0) d.normal_consistency = dot_sum / static_cast<double>(dots);
  return d;
}

}  // namespace

MeshCompareResult compare_meshes(const TriangleMesh& rec, const TriangleMesh& truth,
                                 const MeshCompareOptions& o) {
  o.validate();
  rec.validate("reconstruction");
  truth.validate("truth");
  MeshCompareResult r;
  r.options = o;
  r.reconstruction_area_m2 = rec.area_m2();
  r.truth_area_m2 = truth.area_m2();
  // Different seeds for the two surfaces so that identical meshes do not get identical samples (which
  // would hide nothing, but would make "vs itself" a weaker test of the distances).
  const std::vector<SurfaceSample> rs = sample_surface(rec, o.samples, o.seed);
  const std::vector<SurfaceSample> ts = sample_surface(truth, o.samples, o.seed ^ 0x5DEECE66Dull);
  const MeshTree rec_tree(rec), truth_tree(truth);
  const Directed acc = one_way(rs, truth_tree, truth, o.threshold_m, o.threads);
  const Directed comp = one_way(ts, rec_tree, rec, o.threshold_m, o.threads);
  r.accuracy_m = ErrorStats::of(acc.distances);
  r.completeness_m = ErrorStats::of(comp.distances);
  r.chamfer_m = 0.5 * (r.accuracy_m.mean + r.completeness_m.mean);
  r.hausdorff_m = std::max(r.accuracy_m.max, r.completeness_m.max);
  r.precision = static_cast<double>(acc.within) / static_cast<double>(rs.size());
  r.recall = static_cast<double>(comp.within) / static_cast<double>(ts.size());
  r.fscore = r.precision + r.recall > 0.0 ? 2.0 * r.precision * r.recall / (r.precision + r.recall) : 0.0;
  r.normal_consistency_accuracy = acc.normal_consistency;
  r.normal_consistency_completeness = comp.normal_consistency;
  r.normal_consistency = 0.5 * (acc.normal_consistency + comp.normal_consistency);
  return r;
}

std::vector<MetricRow> MeshCompareResult::rows() const {
  std::vector<MetricRow> rows;
  rows.push_back(count_row("mesh.samples", options.samples));
  rows.push_back(row("mesh.threshold", options.threshold_m, "m"));
  rows.push_back(row("mesh.reconstruction_area", reconstruction_area_m2, "m^2"));
  rows.push_back(row("mesh.truth_area", truth_area_m2, "m^2"));
  accuracy_m.append_rows(rows, "mesh.accuracy", "m");
  completeness_m.append_rows(rows, "mesh.completeness", "m");
  rows.push_back(row("mesh.chamfer", chamfer_m, "m"));
  rows.push_back(row("mesh.hausdorff", hausdorff_m, "m"));
  rows.push_back(row("mesh.precision", precision));
  rows.push_back(row("mesh.recall", recall));
  rows.push_back(row("mesh.fscore", fscore));
  rows.push_back(row("mesh.normal_consistency", normal_consistency));
  return rows;
}

nlohmann::ordered_json MeshCompareResult::to_json() const {
  nlohmann::ordered_json j;
  j["samples"] = options.samples;
  j["threshold_m"] = options.threshold_m;
  j["seed"] = options.seed;
  j["reconstruction_area_m2"] = json_number(reconstruction_area_m2);
  j["truth_area_m2"] = json_number(truth_area_m2);
  j["accuracy_m"] = accuracy_m.to_json();
  j["completeness_m"] = completeness_m.to_json();
  j["chamfer_m"] = json_number(chamfer_m);
  j["hausdorff_m"] = json_number(hausdorff_m);
  j["precision"] = json_number(precision);
  j["recall"] = json_number(recall);
  j["fscore"] = json_number(fscore);
  j["normal_consistency"] = json_number(normal_consistency);
  j["normal_consistency_accuracy"] = json_number(normal_consistency_accuracy);
  j["normal_consistency_completeness"] = json_number(normal_consistency_completeness);
  return j;
}

MeshEvalResult evaluate_mesh(const TriangleMesh& reconstruction, const TriangleMesh& truth,
                             const MeshCompareOptions& options) {
  MeshEvalResult r;
  r.comparison = compare_meshes(reconstruction, truth, options);
  r.topology = check_watertight(reconstruction);
  return r;
}

std::vector<MetricRow> MeshEvalResult::rows() const {
  std::vector<MetricRow> rows = comparison.rows();
  for (MetricRow& x : topology.rows("mesh.topology")) rows.push_back(std::move(x));
  return rows;
}

nlohmann::ordered_json MeshEvalResult::to_json() const {
  nlohmann::ordered_json j = comparison.to_json();
  j["topology"] = topology.to_json();
  return j;
}

}  // namespace auvkit::eval
