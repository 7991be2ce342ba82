#include "eval/points.h"

#include <cassert>
#include <cmath>
#include <unordered_map>

#include "core/error.h"

namespace auvkit::eval {

namespace {

struct Cell {
  int64_t x, y, z;
  bool operator==(const Cell&) const = default;
};

struct CellHash {
  std::size_t operator()(const Cell& c) const {
    // Large odd multipliers spread neighbouring cells over the buckets.
    uint64_t h = static_cast<uint64_t>(c.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(c.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(c.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

Cell cell_of(const Eigen::Vector3d& p, double size, DistanceMode mode) {
  return {static_cast<int64_t>(std::floor(p.x() / size)), static_cast<int64_t>(std::floor(p.y() / size)),
          mode == DistanceMode::k3d ? static_cast<int64_t>(std::floor(p.z() / size)) : 0};
}

}  // namespace

std::string to_string(DistanceMode mode) { return mode == DistanceMode::k3d ? "3d" : "horizontal"; }

DistanceMode parse_distance_mode(std::string_view text) {
  if (text == "3d") return DistanceMode::k3d;
  if (text == "horizontal") return DistanceMode::kHorizontal;
  throw core::UsageError("eval: distance '" + std::string(text) + "', must be 3d or horizontal");
}

double point_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, DistanceMode mode) {
  return mode == DistanceMode::k3d ? (a - b).norm() : (a - b).head<2>().norm();
}

std::vector<AssignmentEdge> pairs_within(std::span<const Eigen::Vector3d> rows,
                                         std::span<const Eigen::Vector3d> cols, double radius_m,
                                         DistanceMode mode) {
  assert(radius_m > 0.0 && std::isfinite(radius_m));
  std::unordered_map<Cell, std::vector<int>, CellHash> grid;
  grid.reserve(cols.size());
  for (std::size_t j = 0; j < cols.size(); ++j) {
    if (!cols[j].allFinite()) continue;
    grid[cell_of(cols[j], radius_m, mode)].push_back(static_cast<int>(j));
  }
  std::vector<AssignmentEdge> edges;
  const int64_t dz_max = mode == DistanceMode::k3d ? 1 : 0;
  for (std::size_t i = 0; i < rows.size(); ++i) {
    if (!rows[i].allFinite()) continue;
    const Cell c = cell_of(rows[i], radius_m, mode);
    // Points within radius_m lie in the same or an adjacent cell.
    for (int64_t dx = -1; dx <= 1; ++dx) {
      for (int64_t dy = -1; dy <= 1; ++dy) {
        for (int64_t dz = -dz_max; dz <= dz_max; ++dz) {
          auto it = grid.find({c.x + dx, c.y + dy, c.z + dz});
          if (it == grid.end()) continue;
          for (int j : it->second) {
            const double d = point_distance(rows[i], cols[static_cast<std::size_t>(j)], mode);
            if (d <= radius_m) edges.push_back({static_cast<int>(i), j, d});
          }
        }
      }
    }
  }
  return edges;
}

}  // namespace auvkit::eval
