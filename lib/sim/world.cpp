#include "sim/world.h"

#include <algorithm>
#include <cmath>

namespace auvkit::sim {
namespace {

// Bilinear interpolation of a node field; outside the grid the edge value continues.
double bilinear(const Seabed& s, const std::vector<float>& field, double north_m, double east_m) {
  if (s.rows == 0 || s.columns == 0 || field.size() != s.rows * s.columns) return std::nan("");
  const double fx = std::clamp((north_m - s.origin_north_m) / s.cell_m, 0.0, static_cast<double>(s.columns - 1));
  const double fy = std::clamp((east_m - s.origin_east_m) / s.cell_m, 0.0, static_cast<double>(s.rows - 1));
  const std::size_t c0 = std::min(static_cast<std::size_t>(fx), s.columns - 1);
  const std::size_t r0 = std::min(static_cast<std::size_t>(fy), s.rows - 1);
  const std::size_t c1 = std::min(c0 + 1, s.columns - 1);
  const std::size_t r1 = std::min(r0 + 1, s.rows - 1);
  const double tx = fx - static_cast<double>(c0);
  const double ty = fy - static_cast<double>(r0);
  const double a = field[s.index(r0, c0)] * (1 - tx) + field[s.index(r0, c1)] * tx;
  const double b = field[s.index(r1, c0)] * (1 - tx) + field[s.index(r1, c1)] * tx;
  return a * (1 - ty) + b * ty;
}

}  // namespace

double Seabed::depth_at(double north_m, double east_m) const { return bilinear(*this, depth_m, north_m, east_m); }

double Seabed::backscatter_at(double north_m, double east_m) const {
  return bilinear(*this, backscatter, north_m, east_m);
}

double Seabed::min_depth_m() const {
  return depth_m.empty() ? std::nan("") : *std::min_element(depth_m.begin(), depth_m.end());
}

double Seabed::max_depth_m() const {
  return depth_m.empty() ? std::nan("") : *std::max_element(depth_m.begin(), depth_m.end());
}

std::string to_string(ObjectShape shape) {
  switch (shape) {
    case ObjectShape::kSphere: return "sphere";
    case ObjectShape::kCylinder: return "cylinder";
    case ObjectShape::kBox: return "box";
    case ObjectShape::kDebris: return "debris";
    case ObjectShape::kWreck: return "wreck";
    case ObjectShape::kMesh: return "mesh";
  }
  return "unknown";
}

double WorldObject::horizontal_radius_m() const {
  double r2 = 0.0;
  for (const auto& v : mesh.vertices_m) {
    const Eigen::Vector3d w = orientation * v;
    r2 = std::max(r2, w.x() * w.x() + w.y() * w.y());
  }
  return std::sqrt(r2);
}

}  // namespace auvkit::sim
