#include "tools/mission_sonar.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <regex>
#include <sstream>
#include <utility>
#include <vector>

#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "core/error.h"
#include "frontend/candidates.h"
#include "geo/rotation.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "tools/frontend_scan.h"
#include "tools/sample_arrays.h"

namespace auvkit::tools {
namespace {

constexpr const char* kStage = "sonar front end: ";

// The features of the frame nearest a keyframe (polar pixels: projected once the mounting is known).
struct KeyframeFrame {
  std::uint64_t stamp_ns = 0;
  double offset_s = 1e300;
  std::vector<detect::FeaturePoint> features;
  std::vector<double> beam_angles_rad;
  double start_range_m = 0.0;
  double range_resolution_m = 0.0;
  double max_range_m = 0.0;
  double vertical_aperture_rad = 0.0;
  bool present() const { return offset_s < 1e299; }
};

struct SonarStream {
  std::string sensor;
  std::vector<KeyframeFrame> frames;  // per graph pose slot
};

// The median DVL range within window_s of t (and the sensor of the sample nearest t), or nullopt.
std::optional<DvlRange> median_range(const std::vector<DvlRange>& ranges, std::uint64_t t, double window_s) {
  const auto window_ns = static_cast<std::uint64_t>(window_s * 1e9);
  auto lo = std::lower_bound(ranges.begin(), ranges.end(), t > window_ns ? t - window_ns : 0,
                             [](const DvlRange& r, std::uint64_t x) { return r.stamp_ns < x; });
  std::vector<double> values;
  std::optional<DvlRange> nearest;
  for (auto it = lo; it != ranges.end() && it->stamp_ns <= t + window_ns; ++it) {
    values.push_back(it->range_m);
    if (!nearest || seconds_apart(it->stamp_ns, t) < seconds_apart(nearest->stamp_ns, t)) nearest = *it;
  }
  if (values.empty()) return std::nullopt;
  std::nth_element(values.begin(), values.begin() + values.size() / 2, values.end());
  nearest->range_m = values[values.size() / 2];
  return nearest;
}

// The level frame's pose in the world as PlanarFactor sees it: (x, y, heading).
frontend::Planar planar_of(const geo::Pose3& T_world_body) {
  return {T_world_body.p_m.x(), T_world_body.p_m.y(), geo::roll_pitch_yaw(T_world_body.q).yaw_rad};
}

// b's level frame seen from a's (the PlanarFactor a -> b convention of lib/slam/factors.h):
//     (dx, dy) = R(yaw_a)^T (p_b - p_a).xy,   dyaw = yaw_b - yaw_a.
frontend::Planar planar_relative(const frontend::Planar& a, const frontend::Planar& b) {
  const double c = std::cos(a.yaw_rad), s = std::sin(a.yaw_rad);
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  return {c * dx + s * dy, -s * dx + c * dy, geo::wrap_pi(b.yaw_rad - a.yaw_rad)};
}

Eigen::Vector2d apply(const frontend::Planar& T, const Eigen::Vector2d& p) {
  const double c = std::cos(T.yaw_rad), s = std::sin(T.yaw_rad);
  return {c * p.x() - s * p.y() + T.x_m, s * p.x() + c * p.y() + T.y_m};
}

// The estimate at t between two keyframe poses (linear in position, slerp in rotation).
geo::Pose3 interpolate(const geo::Pose3& a, std::uint64_t ta, const geo::Pose3& b, std::uint64_t tb,
                       std::uint64_t t) {
  if (tb <= ta) return a;
  const double alpha = std::clamp((static_cast<double>(t) - static_cast<double>(ta)) /
                                      (static_cast<double>(tb) - static_cast<double>(ta)),
                                  0.0, 1.0);
  geo::Pose3 T;
  T.q = a.q.slerp(alpha, b.q);
  T.p_m = a.p_m + alpha * (b.p_m - a.p_m);
  return T;
}

}  // namespace

frontend::NdtOptions mission_ndt_defaults() {
  frontend::NdtOptions o;
  // A seabed FLS frame gives 150-400 features with the extraction below, a quarter to a half of them in
  // the part of the fan a revisit shares (docs/slam/frontends.md): the library's 90 matched points of a
  // dense hull scene would reject them all.
  o.min_matched = 40;
  return o;
}

detect::FeatureOptions mission_sonar_feature_defaults() {
  detect::FeatureOptions o;
  // Twice detect's fraction: NDT needs a few points per 1 m cell of the shared part of the fan.
  o.keep_fraction = 0.01;
  return o;
}

std::optional<std::string> SonarFrontendOptions::check() const {
  auto bad = [](const std::string& field, double value, const std::string& rule) {
    std::ostringstream s;
    s << "sonar." << field << " = " << value << ", must be " << rule;
    return s.str();
  };
  if (plane != "seabed" && plane != "hull") return "sonar.plane = '" + plane + "', must be seabed or hull";
  if (!(altitude_m >= 0)) return bad("altitude_m", altitude_m, ">= 0");
  if (!(standoff_m >= 0)) return bad("standoff_m", standoff_m, ">= 0");
  if (!(range_window_s > 0)) return bad("range_window_s", range_window_s, "> 0");
  if (!(max_frame_offset_s > 0)) return bad("max_frame_offset_s", max_frame_offset_s, "> 0");
  if (candidates_per_keyframe < 1) return bad("candidates_per_keyframe", candidates_per_keyframe, ">= 1");
  if (!(min_predicted_overlap >= 0 && min_predicted_overlap <= 1))
    return bad("min_predicted_overlap", min_predicted_overlap, "in [0, 1]");
  if (!(max_heading_difference_rad > 0 && max_heading_difference_rad <= std::numbers::pi))
    return bad("max_heading_difference_rad", max_heading_difference_rad, "in (0, pi]");
  if (!(sigma_floor_m > 0)) return bad("sigma_floor_m", sigma_floor_m, "> 0");
  if (!(sigma_floor_yaw_rad > 0)) return bad("sigma_floor_yaw_rad", sigma_floor_yaw_rad, "> 0");
  if (!(min_time_separation_s >= 0)) return bad("min_time_separation_s", min_time_separation_s, ">= 0");
  if (!(near_edge_margin_m >= 0)) return bad("near_edge_margin_m", near_edge_margin_m, ">= 0");
  if (!(prior_sigma_per_m >= 0)) return bad("prior_sigma_per_m", prior_sigma_per_m, ">= 0");
  if (!(prior_sigma_floor_m > 0)) return bad("prior_sigma_floor_m", prior_sigma_floor_m, "> 0");
  if (!(prior_yaw_sigma_rad > 0)) return bad("prior_yaw_sigma_rad", prior_yaw_sigma_rad, "> 0");
  if (!(prior_gate_chi2 > 0)) return bad("prior_gate_chi2", prior_gate_chi2, "> 0");
  try {
    std::regex re(topics);
  } catch (const std::regex_error&) {
    return "sonar.topics = '" + topics + "' is not a regular expression";
  }
  if (auto e = ndt.check()) return "sonar." + *e;
  if (auto e = features.check()) return "sonar.features." + *e;
  if (auto e = projection.check()) return "sonar." + *e;
  return std::nullopt;
}

SonarReport& operator+=(SonarReport& total, const SonarReport& round) {
  total.frames = std::max(total.frames, round.frames);
  total.frames_without_range = std::max(total.frames_without_range, round.frames_without_range);
  total.points = std::max(total.points, round.points);
  total.off_plane = std::max(total.off_plane, round.off_plane);
  total.near_edge = std::max(total.near_edge, round.near_edge);
  total.candidates += round.candidates;
  total.accepted += round.accepted;
  for (const auto& [why, n] : round.rejections) total.rejections[why] += n;
  total.seconds += round.seconds;
  return total;
}

SonarReport add_sonar_constraints(const std::string& auv_path, posegraph::PoseGraph& graph,
                                  const SonarFrontendOptions& options, KeyPairs* tried) {
  if (auto e = options.check()) throw core::UsageError(*e);
  SonarReport report;
  if (!options.enabled) return report;
  const auto start = std::chrono::steady_clock::now();
  const auto& poses = graph.poses();
  const KeyframeStamps keyframes = keyframe_stamps(graph);
  if (keyframes.size() < 2) return report;

  const std::regex topics_re(options.topics);
  std::map<std::string, SonarStream> streams;  // by ping topic
  detect::SonarFeatureExtractor extractor(options.features);
  std::vector<float> pixels;
  std::vector<detect::FeaturePoint> features;

  ImagingPing ping;
  const FrontendScan scan = scan_for_frontend(
      auv_path, kStage, [&](const log::MessageView& view, const ParseMessage& parse_or_throw) {
        const std::string& topic = view.channel->topic;
        if (view.schema->name == "auvkit.ImagingPing" && std::regex_search(topic, topics_re)) {
          parse_or_throw(ping);
          SonarStream& stream = streams[topic];
          if (stream.frames.empty()) stream.frames.resize(poses.size());
          if (stream.sensor.empty()) stream.sensor = ping.sensor().empty() ? ping.frame_id() : ping.sensor();
          const std::uint64_t t = ping.stamp_ns();
          // The keyframe(s) this ping is nearer to than their frame so far.
          std::vector<std::size_t> slots;
          for (const auto& [slot, offset] : keyframes_near(keyframes, t, options.max_frame_offset_s))
            if (offset < stream.frames[slot].offset_s) slots.push_back(slot);
          if (slots.empty()) return;
          const int rows = static_cast<int>(ping.range_count()), cols = static_cast<int>(ping.beam_count());
          if (rows == 0 || cols == 0 || ping.beam_angles_rad_size() != cols ||
              !(ping.range_resolution_m() > 0) || !samples_as_fraction(ping.samples(), 1.0, pixels) ||
              pixels.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))
            throw core::InputError(auv_path, view.offset,
                                   std::string(kStage) + topic +
                                       ": an ImagingPing whose samples do not match " +
                                       "beam_count x range_count, without beam angles or range resolution");
          extractor.extract({pixels.data(), rows, cols, cols}, detect::BeamAxis::kColumns, features);
          for (std::size_t slot : slots) {
            KeyframeFrame& f = stream.frames[slot];
            f.stamp_ns = t;
            f.offset_s = seconds_apart(*poses[slot].stamp_ns, t);
            f.features = features;
            f.beam_angles_rad.assign(ping.beam_angles_rad().begin(), ping.beam_angles_rad().end());
            f.start_range_m = ping.start_range_m();
            f.range_resolution_m = ping.range_resolution_m();
            f.max_range_m = ping.start_range_m() + (rows - 1) * ping.range_resolution_m();
            f.vertical_aperture_rad = ping.beam_width_vertical_rad();
          }
        }
      });
  const std::vector<DvlRange>& ranges = scan.dvl_ranges;

  // Distance travelled along the keyframes, for the prior's drift.
  std::vector<double> travelled(keyframes.size(), 0.0);
  for (std::size_t k = 1; k < keyframes.size(); ++k)
    travelled[k] = travelled[k - 1] + (poses[keyframes[k].second].T_world_body.p_m -
                                       poses[keyframes[k - 1].second].T_world_body.p_m)
                                          .norm();

  for (auto& [topic, stream] : streams) {
    const geo::SensorMounting sonar =
        mounting_for(scan, auv_path, kStage, topic, stream.sensor, "sonar", "--sonar off");

    // Per keyframe index: points on the plane in the keyframe's level frame, and the fan's footprint there.
    std::vector<std::vector<Eigen::Vector2d>> points(keyframes.size());
    std::vector<frontend::Polygon> footprints(keyframes.size());
    std::vector<frontend::Planar> level(keyframes.size());
    for (std::size_t k = 0; k < keyframes.size(); ++k) {
      level[k] = planar_of(poses[keyframes[k].second].T_world_body);
      const KeyframeFrame& f = stream.frames[keyframes[k].second];
      if (!f.present()) continue;
      // The plane below (or above) the body origin.
      std::optional<frontend::LocalPlane> plane;
      if (options.plane == "seabed") {
        if (options.altitude_m > 0) {
          plane = frontend::LocalPlane::seabed(options.altitude_m);
        } else if (const auto r = median_range(ranges, f.stamp_ns, options.range_window_s)) {
          // altitude_m is along the vertical from the DVL; the body origin is the lever arm's z above it.
          const auto dvl = scan.mountings.find(r->sensor);
          plane = frontend::LocalPlane::seabed(r->range_m +
                                               (dvl != scan.mountings.end() ? dvl->second.z_m : 0.0));
        }
      } else if (options.standoff_m > 0) {
        plane = frontend::LocalPlane::hull(options.standoff_m);
      } else if (const auto r = median_range(ranges, f.stamp_ns, options.range_window_s)) {
        plane = frontend::LocalPlane::hull(r->range_m);
      }
      if (!plane) {
        ++report.frames_without_range;
        continue;
      }
      // The estimate at the frame's stamp, between the keyframes around it.
      const std::size_t k0 = f.stamp_ns >= keyframes[k].first ? k : (k > 0 ? k - 1 : k);
      const std::size_t k1 = std::min(k0 + 1, keyframes.size() - 1);
      const geo::Pose3 T_world_frame =
          interpolate(poses[keyframes[k0].second].T_world_body, keyframes[k0].first,
                      poses[keyframes[k1].second].T_world_body, keyframes[k1].first, f.stamp_ns);
      const auto rpy = geo::roll_pitch_yaw(T_world_frame.q);
      detect::PolarGeometry geometry;
      geometry.start_range_m = f.start_range_m;
      geometry.range_resolution_m = f.range_resolution_m;
      geometry.beam_angles_rad = f.beam_angles_rad;
      // The near edge: a beam at bearing b first meets the plane along the aperture's edge ray
      //     d = R_level_sonar (cos e cos b, cos e sin b, sin e),   e = +half aperture (seabed, below) or
      //     -half aperture (hull, above),   at slant range r0 = (plane_z - o_z) / d_z.
      const double half_aperture = f.vertical_aperture_rad > 0 ? 0.5 * f.vertical_aperture_rad
                                                               : options.projection.max_abs_elevation_rad;
      const Eigen::Quaterniond q_level_body = geo::from_roll_pitch_yaw(rpy.roll_rad, rpy.pitch_rad, 0.0);
      const Eigen::Matrix3d R_level_sonar = (q_level_body * sonar.q_body_sensor).toRotationMatrix();
      const double plane_from_sonar_m = plane->plane_z_m - (q_level_body * sonar.lever_arm_body_m).z();
      const double edge = plane_from_sonar_m > 0 ? half_aperture : -half_aperture;
      std::vector<detect::FeaturePoint> kept;
      kept.reserve(f.features.size());
      for (const detect::FeaturePoint& p : f.features) {
        const double b = geometry.bearing_rad(p.col);
        const Eigen::Vector3d d =
            R_level_sonar *
            Eigen::Vector3d(std::cos(edge) * std::cos(b), std::cos(edge) * std::sin(b), std::sin(edge));
        const double r0 = plane_from_sonar_m / d.z();
        // Nearer than r0 no elevation within the ping's own aperture reaches the plane.
        if (r0 > 0 && geometry.range_m(p.row) < r0) {
          ++report.off_plane;
          continue;
        }
        if (r0 > 0 && geometry.range_m(p.row) < r0 + options.near_edge_margin_m) {
          ++report.near_edge;
          continue;
        }
        kept.push_back(p);
      }
      std::vector<Eigen::Vector2d> on_plane;
      frontend::PlaneProjectionStats stats;
      try {
        stats = frontend::features_to_plane(kept, geometry, rpy.roll_rad, rpy.pitch_rad, sonar, *plane,
                                            options.projection, on_plane);
      } catch (const core::UsageError& e) {
        throw core::InputError(auv_path, 0, std::string(kStage) + topic + ": " + e.what());
      }
      report.points += static_cast<std::size_t>(stats.projected);
      report.off_plane += static_cast<std::size_t>(stats.off_plane);
      ++report.frames;
      const frontend::Planar T_kf_frame = planar_relative(level[k], planar_of(T_world_frame));
      for (auto& p : on_plane) p = apply(T_kf_frame, p);
      points[k] = std::move(on_plane);

      // The fan on the plane: the ground distances from the sonar of the nearest and farthest slant range
      // that reach it on the boresight, between the outer beams.
      double near_m = 1e300, far_m = 0.0;
      const Eigen::Vector2d apex =
          (geo::from_roll_pitch_yaw(rpy.roll_rad, rpy.pitch_rad, 0.0) * sonar.lever_arm_body_m).head<2>();
      constexpr int kRangeSteps = 64;
      for (int i = 0; i <= kRangeSteps; ++i) {
        const double range = std::max(f.start_range_m, 1e-3) +
                             (f.max_range_m - std::max(f.start_range_m, 1e-3)) * i / kRangeSteps;
        const auto p = frontend::project_to_plane(range, 0.0, rpy.roll_rad, rpy.pitch_rad, sonar, *plane,
                                                  options.projection);
        if (!p) continue;
        const double d = (*p - apex).norm();
        near_m = std::min(near_m, d);
        far_m = std::max(far_m, d);
      }
      const auto [lo, hi] = std::minmax_element(f.beam_angles_rad.begin(), f.beam_angles_rad.end());
      const double fov = std::clamp(*hi - *lo, 1e-3, std::numbers::pi - 1e-3);
      if (far_m > near_m + 1e-3) {
        const double heading = geo::roll_pitch_yaw(sonar.q_body_sensor).yaw_rad + 0.5 * (*hi + *lo);
        footprints[k] = frontend::transform(
            frontend::sonar_fan_footprint(near_m, far_m, fov, 8, apex.x(), apex.y(), heading), T_kf_frame);
      }
    }

    // NDT maps of the reference keyframes, built on first use.
    std::map<std::size_t, frontend::NdtMap> maps;
    for (std::size_t a = 0; a < keyframes.size(); ++a) {
      if (points[a].empty() || footprints[a].empty()) continue;
      const frontend::Polygon world_a = frontend::transform(footprints[a], level[a]);
      std::vector<std::pair<double, std::size_t>> partners;  // (overlap, keyframe index), later ones only
      for (std::size_t b = a + 1; b < keyframes.size(); ++b) {
        if (points[b].empty() || footprints[b].empty()) continue;
        if (seconds_apart(keyframes[a].first, keyframes[b].first) < options.min_time_separation_s) continue;
        const posegraph::Key ka = poses[keyframes[a].second].id, kb = poses[keyframes[b].second].id;
        if (tried && tried->contains({ka, kb})) continue;
        if (std::abs(geo::wrap_pi(level[b].yaw_rad - level[a].yaw_rad)) > options.max_heading_difference_rad)
          continue;
        const double overlap =
            frontend::footprint_overlap(world_a, frontend::transform(footprints[b], level[b]));
        if (overlap >= options.min_predicted_overlap) partners.emplace_back(overlap, b);
      }
      std::sort(partners.begin(), partners.end(), std::greater<>());
      if (partners.size() > static_cast<std::size_t>(options.candidates_per_keyframe))
        partners.resize(static_cast<std::size_t>(options.candidates_per_keyframe));
      for (const auto& [overlap, b] : partners) {
        const posegraph::Key ka = poses[keyframes[a].second].id, kb = poses[keyframes[b].second].id;
        ++report.candidates;
        if (tried) tried->insert({ka, kb});
        auto map = maps.find(a);
        if (map == maps.end()) map = maps.emplace(a, frontend::NdtMap(points[a], options.ndt)).first;
        const frontend::Planar prior = planar_relative(level[a], level[b]);
        const frontend::NdtResult result = frontend::ndt_register(map->second, points[b], prior);
        if (!result.accepted) {
          ++report.rejections[frontend::to_string(result.rejection)];
          continue;
        }
        // Against the navigation's prediction, with its drift-scaled sigmas.
        const double sigma_p =
            options.prior_sigma_floor_m + options.prior_sigma_per_m * (travelled[b] - travelled[a]);
        const Eigen::Vector3d d(result.T_ref_scan.x_m - prior.x_m, result.T_ref_scan.y_m - prior.y_m,
                                geo::wrap_pi(result.T_ref_scan.yaw_rad - prior.yaw_rad));
        const double chi2 = (d.head<2>().squaredNorm()) / (sigma_p * sigma_p) +
                            d.z() * d.z() / (options.prior_yaw_sigma_rad * options.prior_yaw_sigma_rad);
        if (chi2 > options.prior_gate_chi2) {
          ++report.rejections["far_from_prior"];
          continue;
        }
        posegraph::PlanarFactor factor = frontend::to_planar_factor(result, ka, kb);
        // information = (NDT covariance + floor)^-1
        Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
        Eigen::LDLT<Eigen::Matrix3d> ldlt(factor.information);
        if (ldlt.info() == Eigen::Success && ldlt.isPositive())
          covariance = ldlt.solve(Eigen::Matrix3d::Identity());
        covariance.diagonal() += Eigen::Vector3d(options.sigma_floor_m * options.sigma_floor_m,
                                                 options.sigma_floor_m * options.sigma_floor_m,
                                                 options.sigma_floor_yaw_rad * options.sigma_floor_yaw_rad);
        factor.information = covariance.inverse();
        factor.kind = posegraph::EdgeKind::kLoopClosure;
        factor.source = {topic + " " + std::to_string(ka) + "->" + std::to_string(kb), 0};
        graph.planar_constraints.push_back(factor);
        ++report.accepted;
      }
    }
  }
  report.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace auvkit::tools
