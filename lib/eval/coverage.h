// Coverage of a structure by a plan: which fraction of a true surface (a TriangleMesh, /truth/mesh) a
// sensor sees from a list of viewpoints (a CoveragePlan's waypoints, or the vehicle's true trajectory).
// An independent check of plan-coverage's own figure: it uses none of the planner's code.
//
// Frames (docs/frames.md): world NED; a viewpoint is the vehicle's pose, R_world_body = Rz(yaw) Ry(pitch)
// Rx(roll); the sensor sits at p_sensor = p + R_world_body l (lever arm l) with
// R_world_sensor = R_world_body Rz(mounting_yaw) Ry(mounting_pitch); its x axis is the boresight, y
// starboard, z down. Positive pitch raises the boresight (ZYX, z down): a sensor tilted down by 20 deg has
// mounting_pitch = -20 deg.
//
// A surface point x with unit face normal n is seen from a viewpoint when, with v = x - p_sensor,
// r = |v| and (vx, vy, vz) = R_world_sensor^T v:
//   range       r_min <= r <= r_max
//   field of view  |atan2(vy, vx)| <= hfov / 2   and   |atan2(vz, sqrt(vx^2 + vy^2))| <= vfov / 2
//   incidence   acos(|n . v| / r) <= max_incidence       (either face: orientation-blind, as echoes are)
//   occlusion   the ray from p_sensor along v meets no triangle closer than r - tolerance
//               (MeshTree::first_hit; the point's own triangle is met at r, a neighbour sharing its edge
//               within the tolerance)
// and covered when some viewpoint sees it.
//
// Estimate over N points sampled uniformly by area (sample_surface, seeded):
//   coverage fraction  f = covered / N,   standard error sqrt(f (1 - f) / N)  (binomial)
//   covered area       f A,   uncovered area (1 - f) A,   A = the mesh's area
// Per viewpoint k (optional, in the given order): visible_k = fraction of the samples it sees;
// gain_k = fraction first seen from k (not from viewpoints 0..k-1); the gains sum to f.
// The uncovered samples are split by the last test they failed from their best viewpoint: out of range of
// every viewpoint, in range but outside every field of view, in view but too oblique, or occluded.
//
// Cost: viewpoints are bucketed in a hash grid of cell r_max, so a sample tests only the viewpoints within
// reach, and one ray per candidate that passes the cheap tests.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "eval/mesh.h"
#include "eval/report.h"

namespace auvkit::eval {

// A vehicle pose the sensor looks from (world NED).
struct Viewpoint {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;
  double roll_rad = 0.0;
};

struct CoverageSensor {
  double max_range_m = 30.0;
  double min_range_m = 0.0;
  double horizontal_fov_rad = 1.0471975511965976;  // 60 deg, full width about the boresight
  double vertical_fov_rad = 0.3490658503988659;    // 20 deg
  double max_incidence_rad = 1.3089969389957472;   // 75 deg from the surface normal
  double mounting_yaw_rad = 0.0;                   // boresight relative to the vehicle's bow
  double mounting_pitch_rad = 0.0;
  Eigen::Vector3d lever_arm_m = Eigen::Vector3d::Zero();  // sensor position in the body frame
  // Names the field, value and rule (core::UsageError).
  void validate() const;
};

struct CoverageOptions {
  CoverageSensor sensor;
  std::size_t samples = 20'000;
  uint64_t seed = 1;
  double occlusion_tolerance_m = 1e-3;
  bool per_viewpoint = false;  // visible fraction and gain of each viewpoint (costs a ray per pair)
  unsigned threads = 0;        // 0 = all cores; results do not depend on it
  void validate() const;
};

struct ViewpointCoverage {
  std::size_t visible_samples = 0;
  std::size_t new_samples = 0;
  double visible_fraction = 0.0;
  double gain = 0.0;
};

struct CoverageResult {
  CoverageOptions options;
  std::size_t viewpoints = 0;
  std::size_t samples = 0;
  std::size_t covered_samples = 0;
  double surface_area_m2 = 0.0;
  double coverage_fraction = 0.0;
  double coverage_stderr = 0.0;
  double covered_area_m2 = 0.0;
  double uncovered_area_m2 = 0.0;
  // Uncovered samples by the furthest test they passed (see the header comment).
  std::size_t out_of_range = 0;
  std::size_t out_of_view = 0;
  std::size_t too_oblique = 0;
  std::size_t occluded = 0;
  std::vector<ViewpointCoverage> per_viewpoint;  // when options.per_viewpoint

  std::vector<MetricRow> rows() const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

// The sensor's position and orientation for a vehicle viewpoint (see the header comment).
Eigen::Vector3d sensor_position(const Viewpoint& viewpoint, const CoverageSensor& sensor);
Eigen::Matrix3d sensor_rotation(const Viewpoint& viewpoint, const CoverageSensor& sensor);  // R_world_sensor

// The mesh validated; throws core::InputError for a mesh without area, core::UsageError for bad options.
// No viewpoints: coverage 0.
CoverageResult evaluate_coverage(const TriangleMesh& mesh, std::span<const Viewpoint> viewpoints,
                                 const CoverageOptions& options = {});

}  // namespace auvkit::eval
