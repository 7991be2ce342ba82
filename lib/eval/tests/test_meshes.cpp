#include "eval/tests/test_meshes.h"

#include <Eigen/Geometry>
#include <cmath>
#include <map>
#include <numbers>
#include <utility>

namespace auvkit::eval::test_meshes {

TriangleMesh unit_cube() {
  TriangleMesh m;
  for (int z = 0; z < 2; ++z) {
    for (int y = 0; y < 2; ++y) {
      for (int x = 0; x < 2; ++x) m.vertices_m.emplace_back(x, y, z);
    }
  }
  // Each face as two triangles, normal (b - a) x (c - a) pointing out (checked by hand per face:
  // e.g. bottom (0, 2, 3): (0,1,0) x (1,1,0) = (0,0,-1)).
  m.triangles = {{0, 2, 3}, {0, 3, 1},   // z = 0, normal -z
                 {4, 5, 7}, {4, 7, 6},   // z = 1, +z
                 {0, 1, 5}, {0, 5, 4},   // y = 0, -y
                 {2, 6, 7}, {2, 7, 3},   // y = 1, +y
                 {0, 4, 6}, {0, 6, 2},   // x = 0, -x
                 {1, 3, 7}, {1, 7, 5}};  // x = 1, +x
  return m;
}

TriangleMesh icosphere(int subdivisions, double radius) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriangleMesh m;
  m.vertices_m = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                  {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (auto& v : m.vertices_m) v.normalize();
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> midpoint;
    auto mid = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      const uint32_t idx = static_cast<uint32_t>(m.vertices_m.size());
      m.vertices_m.push_back((m.vertices_m[a] + m.vertices_m[b]).normalized());
      midpoint.emplace(key, idx);
      return idx;
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& f : m.triangles) {
      const uint32_t ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  for (auto& v : m.vertices_m) v *= radius;
  if (signed_volume(m) < 0.0) {
    for (auto& f : m.triangles) std::swap(f[1], f[2]);
  }
  return m;
}

TriangleMesh torus(int n, int k, double R, double r) {
  TriangleMesh m;
  const double two_pi = 2.0 * std::numbers::pi;
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      const double u = two_pi * i / n, v = two_pi * j / k;
      m.vertices_m.emplace_back((R + r * std::cos(v)) * std::cos(u), (R + r * std::cos(v)) * std::sin(u),
                                r * std::sin(v));
    }
  }
  auto id = [&](int i, int j) { return static_cast<uint32_t>(((i + n) % n) * k + (j + k) % k); };
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < k; ++j) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

TriangleMesh grid_plane(int nx, int ny, double size, double z) {
  TriangleMesh m;
  for (int j = 0; j <= ny; ++j) {
    for (int i = 0; i <= nx; ++i) m.vertices_m.emplace_back(size * i / nx, size * j / ny, z);
  }
  auto id = [&](int i, int j) { return static_cast<uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      m.triangles.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      m.triangles.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  return m;
}

double signed_volume(const TriangleMesh& mesh) {
  double v = 0.0;
  for (const auto& f : mesh.triangles) {
    v += mesh.vertices_m[f[0]].dot(mesh.vertices_m[f[1]].cross(mesh.vertices_m[f[2]]));
  }
  return v / 6.0;
}

}  // namespace auvkit::eval::test_meshes
