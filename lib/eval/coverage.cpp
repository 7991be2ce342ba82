#include "eval/coverage.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <thread>
#include <unordered_map>

#include "core/error.h"
#include "eval/mesh_tree.h"
#include "geo/rotation.h"

namespace auvkit::eval {
namespace {

void require(bool ok, const std::string& field, double value, const std::string& rule) {
  if (!ok)
    throw core::UsageError("eval.coverage." + field + " = " + format_value(value) + ", must be " + rule);
}

// How far a sample got with its best viewpoint; the order of the tests.
enum Stage : int { kOutOfRange = 0, kOutOfView = 1, kTooOblique = 2, kOccluded = 3, kSeen = 4 };

struct CellKey {
  int64_t x, y, z;
  bool operator==(const CellKey&) const = default;
};
struct CellKeyHash {
  std::size_t operator()(const CellKey& k) const {
    uint64_t h = static_cast<uint64_t>(k.x) * 0x9E3779B97F4A7C15ull;
    h ^= static_cast<uint64_t>(k.y) * 0xC2B2AE3D27D4EB4Full + (h << 6) + (h >> 2);
    h ^= static_cast<uint64_t>(k.z) * 0x165667B19E3779F9ull + (h << 6) + (h >> 2);
    return static_cast<std::size_t>(h);
  }
};

CellKey cell_of(const Eigen::Vector3d& p, double cell_m) {
  return {static_cast<int64_t>(std::floor(p.x() / cell_m)), static_cast<int64_t>(std::floor(p.y() / cell_m)),
          static_cast<int64_t>(std::floor(p.z() / cell_m))};
}

struct SensorPose {
  Eigen::Vector3d position_m;
  Eigen::Matrix3d R_sensor_world;  // transpose of R_world_sensor
};

class Visibility {
 public:
  Visibility(const TriangleMesh& mesh, std::span<const Viewpoint> viewpoints, const CoverageOptions& o)
      : tree_(mesh), options_(o) {
    const CoverageSensor& s = o.sensor;
    half_hfov_ = s.horizontal_fov_rad / 2;
    half_vfov_ = s.vertical_fov_rad / 2;
    cos_max_incidence_ = std::cos(s.max_incidence_rad);
    poses_.reserve(viewpoints.size());
    for (std::size_t k = 0; k < viewpoints.size(); ++k) {
      SensorPose p{sensor_position(viewpoints[k], s), sensor_rotation(viewpoints[k], s).transpose()};
      cells_[cell_of(p.position_m, s.max_range_m)].push_back(static_cast<uint32_t>(k));
      poses_.push_back(p);
    }
  }

  // Viewpoints whose sensor is within one cell (r_max) of x along each axis, in ascending order.
  void candidates(const Eigen::Vector3d& x, std::vector<uint32_t>& out) const {
    out.clear();
    const CellKey c = cell_of(x, options_.sensor.max_range_m);
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find({c.x + dx, c.y + dy, c.z + dz});
          if (it != cells_.end()) out.insert(out.end(), it->second.begin(), it->second.end());
        }
    std::sort(out.begin(), out.end());
  }

  Stage test(const SurfaceSample& s, uint32_t k) const {
    const SensorPose& pose = poses_[k];
    const CoverageSensor& sensor = options_.sensor;
    const Eigen::Vector3d v = s.point_m - pose.position_m;
    const double r = v.norm();
    if (!(r >= sensor.min_range_m && r <= sensor.max_range_m)) return kOutOfRange;
    const Eigen::Vector3d vs = pose.R_sensor_world * v;
    const double azimuth = std::atan2(vs.y(), vs.x());
    const double elevation = std::atan2(vs.z(), std::hypot(vs.x(), vs.y()));
    if (!(std::abs(azimuth) <= half_hfov_ && std::abs(elevation) <= half_vfov_)) return kOutOfView;
    if (r == 0.0 || std::abs(s.normal.dot(v)) / r < cos_max_incidence_) return kTooOblique;
    const MeshTree::Hit hit = tree_.first_hit(pose.position_m, v, r - options_.occlusion_tolerance_m);
    return hit.found() ? kOccluded : kSeen;
  }

  std::size_t viewpoint_count() const { return poses_.size(); }

 private:
  MeshTree tree_;
  const CoverageOptions& options_;
  double half_hfov_ = 0.0, half_vfov_ = 0.0, cos_max_incidence_ = 0.0;
  std::vector<SensorPose> poses_;
  std::unordered_map<CellKey, std::vector<uint32_t>, CellKeyHash> cells_;
};

// What one thread accumulates over its share of the samples.
struct Tally {
  std::size_t covered = 0;
  std::size_t by_stage[5] = {0, 0, 0, 0, 0};
  std::vector<std::size_t> visible, first_seen;
};

void tally_samples(const Visibility& vis, std::span<const SurfaceSample> samples, bool per_viewpoint,
                   Tally& t) {
  t.visible.assign(per_viewpoint ? vis.viewpoint_count() : 0, 0);
  t.first_seen.assign(per_viewpoint ? vis.viewpoint_count() : 0, 0);
  std::vector<uint32_t> cands;
  for (const SurfaceSample& s : samples) {
    vis.candidates(s.point_m, cands);
    int best = kOutOfRange;
    bool seen = false;
    for (uint32_t k : cands) {
      const Stage stage = vis.test(s, k);
      best = std::max<int>(best, stage);
      if (stage != kSeen) continue;
      if (!per_viewpoint) {
        seen = true;
        break;
      }
      ++t.visible[k];
      if (!seen) ++t.first_seen[k];
      seen = true;
    }
    if (seen) ++t.covered;
    ++t.by_stage[best];
  }
}

}  // namespace

void CoverageSensor::validate() const {
  require(max_range_m > 0.0 && std::isfinite(max_range_m), "sensor.max_range_m", max_range_m,
          "finite and > 0");
  require(min_range_m >= 0.0 && min_range_m < max_range_m, "sensor.min_range_m", min_range_m,
          "in [0, max_range_m)");
  require(horizontal_fov_rad > 0.0 && horizontal_fov_rad <= 2 * std::numbers::pi, "sensor.horizontal_fov_rad",
          horizontal_fov_rad, "in (0, 2 pi]");
  require(vertical_fov_rad > 0.0 && vertical_fov_rad <= std::numbers::pi, "sensor.vertical_fov_rad",
          vertical_fov_rad, "in (0, pi]");
  require(max_incidence_rad > 0.0 && max_incidence_rad <= std::numbers::pi / 2, "sensor.max_incidence_rad",
          max_incidence_rad, "in (0, pi / 2]");
  require(std::isfinite(mounting_yaw_rad), "sensor.mounting_yaw_rad", mounting_yaw_rad, "finite");
  require(std::isfinite(mounting_pitch_rad), "sensor.mounting_pitch_rad", mounting_pitch_rad, "finite");
  if (!lever_arm_m.allFinite()) throw core::UsageError("eval.coverage.sensor.lever_arm_m must be finite");
}

void CoverageOptions::validate() const {
  sensor.validate();
  if (samples == 0) throw core::UsageError("eval.coverage.samples = 0, must be >= 1");
  require(occlusion_tolerance_m >= 0.0 && std::isfinite(occlusion_tolerance_m), "occlusion_tolerance_m",
          occlusion_tolerance_m, "finite and >= 0");
}

Eigen::Matrix3d sensor_rotation(const Viewpoint& viewpoint, const CoverageSensor& sensor) {
  const Eigen::Quaterniond q_world_body =
      geo::from_roll_pitch_yaw(viewpoint.roll_rad, viewpoint.pitch_rad, viewpoint.yaw_rad);
  const Eigen::Quaterniond q_body_sensor =
      geo::from_roll_pitch_yaw(0.0, sensor.mounting_pitch_rad, sensor.mounting_yaw_rad);
  return (q_world_body * q_body_sensor).toRotationMatrix();
}

Eigen::Vector3d sensor_position(const Viewpoint& viewpoint, const CoverageSensor& sensor) {
  const Eigen::Quaterniond q_world_body =
      geo::from_roll_pitch_yaw(viewpoint.roll_rad, viewpoint.pitch_rad, viewpoint.yaw_rad);
  return viewpoint.position_m + q_world_body * sensor.lever_arm_m;
}

CoverageResult evaluate_coverage(const TriangleMesh& mesh, std::span<const Viewpoint> viewpoints,
                                 const CoverageOptions& options) {
  options.validate();
  mesh.validate();
  for (std::size_t k = 0; k < viewpoints.size(); ++k) {
    const Viewpoint& v = viewpoints[k];
    if (!v.position_m.allFinite() || !std::isfinite(v.yaw_rad) || !std::isfinite(v.pitch_rad) ||
        !std::isfinite(v.roll_rad))
      throw core::InputError("viewpoints", std::nullopt,
                             "eval.coverage: viewpoint " + std::to_string(k) + " is not finite");
  }
  CoverageResult r;
  r.options = options;
  r.viewpoints = viewpoints.size();
  r.surface_area_m2 = mesh.area_m2();
  const std::vector<SurfaceSample> samples = sample_surface(mesh, options.samples, options.seed);
  r.samples = samples.size();
  const Visibility vis(mesh, viewpoints, options);

  unsigned threads =
      options.threads == 0 ? std::max(1u, std::thread::hardware_concurrency()) : options.threads;
  threads =
      static_cast<unsigned>(std::min<std::size_t>(threads, std::max<std::size_t>(1, samples.size() / 256)));
  std::vector<Tally> tallies(threads);
  const std::span<const SurfaceSample> all(samples);
  auto share = [&](unsigned t) {
    const std::size_t n = all.size();
    return all.subspan(n * t / threads, n * (t + 1) / threads - n * t / threads);
  };
  if (threads <= 1) {
    tally_samples(vis, all, options.per_viewpoint, tallies[0]);
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (unsigned t = 0; t < threads; ++t)
      pool.emplace_back([&, t] { tally_samples(vis, share(t), options.per_viewpoint, tallies[t]); });
    for (auto& th : pool) th.join();
  }

  std::size_t by_stage[5] = {0, 0, 0, 0, 0};
  if (options.per_viewpoint) r.per_viewpoint.resize(viewpoints.size());
  for (const Tally& t : tallies) {
    r.covered_samples += t.covered;
    for (int s = 0; s < 5; ++s) by_stage[s] += t.by_stage[s];
    for (std::size_t k = 0; k < r.per_viewpoint.size(); ++k) {
      r.per_viewpoint[k].visible_samples += t.visible[k];
      r.per_viewpoint[k].new_samples += t.first_seen[k];
    }
  }
  const double n = static_cast<double>(r.samples);
  for (auto& v : r.per_viewpoint) {
    v.visible_fraction = static_cast<double>(v.visible_samples) / n;
    v.gain = static_cast<double>(v.new_samples) / n;
  }
  r.out_of_range = by_stage[kOutOfRange];
  r.out_of_view = by_stage[kOutOfView];
  r.too_oblique = by_stage[kTooOblique];
  r.occluded = by_stage[kOccluded];
  r.coverage_fraction = static_cast<double>(r.covered_samples) / n;
  r.coverage_stderr = std::sqrt(r.coverage_fraction * (1.0 - r.coverage_fraction) / n);
  r.covered_area_m2 = r.coverage_fraction * r.surface_area_m2;
  r.uncovered_area_m2 = r.surface_area_m2 - r.covered_area_m2;
  return r;
}

std::vector<MetricRow> CoverageResult::rows() const {
  std::vector<MetricRow> rows;
  rows.push_back(count_row("coverage.viewpoints", viewpoints));
  rows.push_back(count_row("coverage.samples", samples));
  rows.push_back(row("coverage.surface_area", surface_area_m2, "m^2"));
  rows.push_back(row("coverage.fraction", coverage_fraction));
  rows.push_back(row("coverage.fraction_stderr", coverage_stderr));
  rows.push_back(row("coverage.covered_area", covered_area_m2, "m^2"));
  rows.push_back(row("coverage.uncovered_area", uncovered_area_m2, "m^2"));
  rows.push_back(count_row("coverage.uncovered.out_of_range", out_of_range));
  rows.push_back(count_row("coverage.uncovered.out_of_view", out_of_view));
  rows.push_back(count_row("coverage.uncovered.too_oblique", too_oblique));
  rows.push_back(count_row("coverage.uncovered.occluded", occluded));
  return rows;
}

nlohmann::ordered_json CoverageResult::to_json() const {
  const CoverageSensor& s = options.sensor;
  nlohmann::ordered_json j;
  j["sensor"] = {{"max_range_m", s.max_range_m},
                 {"min_range_m", s.min_range_m},
                 {"horizontal_fov_rad", s.horizontal_fov_rad},
                 {"vertical_fov_rad", s.vertical_fov_rad},
                 {"max_incidence_rad", s.max_incidence_rad},
                 {"mounting_yaw_rad", s.mounting_yaw_rad},
                 {"mounting_pitch_rad", s.mounting_pitch_rad},
                 {"lever_arm_m", json_vector(s.lever_arm_m)}};
  j["seed"] = options.seed;
  j["occlusion_tolerance_m"] = options.occlusion_tolerance_m;
  j["viewpoints"] = viewpoints;
  j["samples"] = samples;
  j["covered_samples"] = covered_samples;
  j["surface_area_m2"] = json_number(surface_area_m2);
  j["coverage_fraction"] = json_number(coverage_fraction);
  j["coverage_stderr"] = json_number(coverage_stderr);
  j["covered_area_m2"] = json_number(covered_area_m2);
  j["uncovered_area_m2"] = json_number(uncovered_area_m2);
  j["uncovered"] = {{"out_of_range", out_of_range},
                    {"out_of_view", out_of_view},
                    {"too_oblique", too_oblique},
                    {"occluded", occluded}};
  if (options.per_viewpoint) {
    nlohmann::ordered_json pv = nlohmann::ordered_json::array();
    for (const auto& v : per_viewpoint)
      pv.push_back({{"visible_fraction", json_number(v.visible_fraction)}, {"gain", json_number(v.gain)}});
    j["per_viewpoint"] = std::move(pv);
  }
  return j;
}

}  // namespace auvkit::eval
