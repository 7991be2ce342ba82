// Point objects shared by the detection and tracking metrics: an id, a class and a position in world NED,
// the distance used to compare them, and the search for the pairs within a radius.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "eval/assignment.h"

namespace auvkit::eval {

// A detection, a track's state or a true object, reduced to what the metrics compare.
struct ObjectPoint {
  uint64_t id = 0;                                       // detection id, track id or truth object id
  std::string class_name;                                // "" when unclassified
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // world NED
  double score = 0.0;                                    // detector confidence (ignored for truth)
};

// k3d: |a - b|.  kHorizontal: |(a - b)_{north, east}|, ignoring depth: the right choice for seabed objects
// found by side-scan, whose depth comes from the vehicle's altitude rather than the sonar.
enum class DistanceMode { k3d, kHorizontal };
std::string to_string(DistanceMode mode);                 // "3d", "horizontal"
DistanceMode parse_distance_mode(std::string_view text);  // throws core::UsageError

double point_distance(const Eigen::Vector3d& a, const Eigen::Vector3d& b, DistanceMode mode);

// Every pair (i, j) with point_distance(rows[i], cols[j]) <= radius_m, cost = that distance. A uniform
// hash grid of cell radius_m makes this O(n + m + pairs) instead of O(n m). radius_m > 0 and finite.
std::vector<AssignmentEdge> pairs_within(std::span<const Eigen::Vector3d> rows,
                                         std::span<const Eigen::Vector3d> cols, double radius_m,
                                         DistanceMode mode);

}  // namespace auvkit::eval
