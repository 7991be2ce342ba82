// Triangle meshes and their accuracy: a reconstruction (mesh-build) against the true structure
// (/truth/mesh), by exact point-to-triangle distances between points sampled uniformly on both surfaces.
//
// Distances. d(x, M) = min over triangles T of M of |x - closest_point_on_triangle(x, T)| (Ericson,
// "Real-Time Collision Detection", 2005, section 5.1.5), found with a bounding-volume tree (mesh_tree.h).
// With R = N samples of the reconstruction and G = N samples of the truth:
//   accuracy      a_r = d(r, truth)            for r in R   (ErrorStats; how far the model is from the truth)
//   completeness  c_g = d(g, reconstruction)   for g in G   (how much of the truth the model covers)
//   Chamfer       = (mean a + mean c) / 2   (the symmetric "Chamfer-L1" of Mescheder et al. 2019; for two
//                   concentric spheres it is the difference of their radii)
//   Hausdorff     = max(max a, max c)
//   precision P(tau) = fraction of a_r < tau,   recall R(tau) = fraction of c_g < tau,
//   F(tau) = 2 P R / (P + R)          (Knapitsch et al., "Tanks and Temples", SIGGRAPH 2017)
//   normal consistency = (mean_r |n(r) . n_truth(closest point)| + mean_g |n(g) . n_rec(closest point)|) / 2
//                   with face normals (Mescheder et al. 2019); 1 for parallel surfaces, orientation-blind.
// Sampling: triangles drawn with probability proportional to their area, points by
//   p = (1 - sqrt u) a + sqrt u (1 - v) b + sqrt u v c,   u, v uniform on [0, 1)
// which is uniform on the triangle (Osada et al., "Shape distributions", 2002), from a seeded 64-bit
// Mersenne Twister with the bits turned into doubles here, so the same seed gives the same samples on every
// platform.
//
// Watertightness (topology only, on vertex indices: weld coincident vertices of a triangle soup first):
// over the undirected edges of the non-degenerate triangles,
//   boundary edge      used by one triangle
//   non-manifold edge  used by three or more
//   misoriented edge   used by two triangles that traverse it in the same direction (inconsistent winding)
//   watertight         no boundary, non-manifold or misoriented edge (and at least one triangle)
//   Euler characteristic chi = V - E + F (V = vertices used by a non-degenerate triangle);
//   genus g = (2 k - chi) / 2 summed over the k connected components, defined when watertight
//   (a sphere: chi = 2, g = 0; a torus: chi = 0, g = 1).
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "eval/report.h"

namespace auvkit::eval {

struct TriangleMesh {
  std::vector<Eigen::Vector3d> vertices_m;
  std::vector<std::array<uint32_t, 3>> triangles;  // counter-clockwise seen from outside

  double area_m2() const;
  // Throws core::InputError naming the first triangle with an index out of range or a non-finite vertex.
  void validate(const std::string& name = "mesh") const;
};

// The point of triangle (a, b, c) closest to p (Ericson 5.1.5: Voronoi regions of vertices, edges, face).
// Degenerate triangles (collinear or coincident corners) are handled: the answer is the closest point of
// the segment(s) they collapse to.
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c);
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                               const Eigen::Vector3d& c);
// Unit normal (b - a) x (c - a) / |...|; zero for a degenerate triangle.
Eigen::Vector3d triangle_normal(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);

struct SurfaceSample {
  Eigen::Vector3d point_m;
  Eigen::Vector3d normal;  // the triangle's unit normal
  uint32_t triangle = 0;
};

// count points uniformly distributed over the surface by area. Throws core::InputError if the mesh has no
// area.
std::vector<SurfaceSample> sample_surface(const TriangleMesh& mesh, std::size_t count, uint64_t seed);

// Vertices closer than tolerance_m merged (the first one of a cluster is kept), triangles re-indexed;
// tolerance 0 merges exact duplicates only. STL files and many soups need this before check_watertight.
TriangleMesh weld_vertices(const TriangleMesh& mesh, double tolerance_m);

struct WatertightResult {
  std::size_t vertices = 0;  // used by a non-degenerate triangle
  std::size_t unused_vertices = 0;
  std::size_t triangles = 0;
  std::size_t degenerate_triangles = 0;  // a repeated vertex index: left out of everything below
  std::size_t edges = 0;
  std::size_t boundary_edges = 0;
  std::size_t non_manifold_edges = 0;
  std::size_t misoriented_edges = 0;
  std::size_t components = 0;
  long euler_characteristic = 0;
  std::optional<long> genus;  // when watertight
  bool watertight = false;

  std::vector<MetricRow> rows(const std::string& prefix = "mesh") const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

WatertightResult check_watertight(const TriangleMesh& mesh);

struct MeshCompareOptions {
  std::size_t samples = 100'000;  // per mesh
  double threshold_m = 0.1;       // tau of precision, recall and F-score
  uint64_t seed = 1;
  unsigned threads = 0;  // for the distance queries; 0 = all cores. Results do not depend on it.
  void validate() const;
};

struct MeshCompareResult {
  MeshCompareOptions options;
  double reconstruction_area_m2 = 0.0;
  double truth_area_m2 = 0.0;
  ErrorStats accuracy_m;      // reconstruction samples -> truth
  ErrorStats completeness_m;  // truth samples -> reconstruction
  double chamfer_m = 0.0;
  double hausdorff_m = 0.0;
  double precision = 0.0;
  double recall = 0.0;
  double fscore = 0.0;
  double normal_consistency = 0.0;
  double normal_consistency_accuracy = 0.0;      // reconstruction -> truth direction
  double normal_consistency_completeness = 0.0;  // truth -> reconstruction direction

  std::vector<MetricRow> rows() const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

// Both meshes validated; throws core::InputError for a mesh without area.
MeshCompareResult compare_meshes(const TriangleMesh& reconstruction, const TriangleMesh& truth,
                                 const MeshCompareOptions& options = {});

// Accuracy and completeness, watertightness of the reconstruction: what auv-eval reports for a mesh.
struct MeshEvalResult {
  MeshCompareResult comparison;
  WatertightResult topology;  // of the reconstruction, as given (not welded)

  std::vector<MetricRow> rows() const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

MeshEvalResult evaluate_mesh(const TriangleMesh& reconstruction, const TriangleMesh& truth,
                             const MeshCompareOptions& options = {});

}  // namespace auvkit::eval
