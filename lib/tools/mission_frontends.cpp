#include "tools/mission_frontends.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <regex>
#include <sstream>
#include <utility>
#include <vector>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/RawImage.pb.h"
#include "geo/rotation.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "tools/frontend_scan.h"

namespace auvkit::tools {
namespace {

constexpr const char* kStage = "camera front end: ";

std::uint64_t stamp_of(const google::protobuf::Timestamp& t) {
  return static_cast<std::uint64_t>(t.seconds()) * 1000000000ULL + static_cast<std::uint64_t>(t.nanos());
}

// One image per keyframe (the nearest in time), kept only while it is the nearest seen so far.
struct KeyframeImage {
  std::uint64_t stamp_ns = 0;
  double offset_s = 1e300;
  foxglove::RawImage image;
};

struct CameraStream {
  std::string sensor;
  std::vector<KeyframeImage> frames;  // per graph pose slot
};

// "/camera/<name>/raw" and "/camera/<name>/calibration" belong to "/camera/<name>".
std::string camera_base(const std::string& topic, std::string_view suffix) {
  return topic.ends_with(suffix) ? topic.substr(0, topic.size() - suffix.size()) : topic;
}

// The DVL's range to its lock target nearest t (within 5 s), else fallback_m.
double nearest_range(const std::vector<DvlRange>& ranges, std::uint64_t t, double fallback_m) {
  if (ranges.empty()) return fallback_m;
  auto it = std::lower_bound(ranges.begin(), ranges.end(), t,
                             [](const DvlRange& r, std::uint64_t x) { return r.stamp_ns < x; });
  if (it == ranges.end()) return ranges.back().range_m;
  if (it != ranges.begin() && seconds_apart((it - 1)->stamp_ns, t) < seconds_apart(it->stamp_ns, t)) --it;
  return seconds_apart(it->stamp_ns, t) < 5.0 ? it->range_m : fallback_m;
}

// Fraction of image i's pixels whose scene point (at depth_i along i's optical axis) image j sees too.
double predicted_overlap(const vision::PinholeCamera& camera, const geo::Pose3& T_ci_cj, double depth_i_m) {
  const geo::Pose3 T_cj_ci = T_ci_cj.inverse();
  int seen = 0, total = 0;
  constexpr int kSamples = 8;
  for (int a = 0; a < kSamples; ++a) {
    for (int b = 0; b < kSamples; ++b) {
      const Eigen::Vector2d pixel((a + 0.5) * camera.width / kSamples, (b + 0.5) * camera.height / kSamples);
      const Eigen::Vector3d ray = camera.unproject(pixel);
      if (ray.z() <= 1e-6) continue;
      ++total;
      const Eigen::Vector3d p_ci = ray * (depth_i_m / ray.z());
      const auto uv = camera.project(T_cj_ci.q * p_ci + T_cj_ci.p_m);
      if (uv && camera.contains(*uv)) ++seen;
    }
  }
  return total > 0 ? static_cast<double>(seen) / total : 0.0;
}

vision::GreyImageView view_of(const foxglove::RawImage& image) {
  return {static_cast<int>(image.width()), static_cast<int>(image.height()), image.step(),
          reinterpret_cast<const std::uint8_t*>(image.data().data())};
}

}  // namespace

std::optional<std::string> CameraFrontendOptions::check() const {
  // "camera.<name> = <value>, must be <rule>"
  auto bad = [](const char* name, double value, const char* rule) {
    std::ostringstream s;
    s << "camera." << name << " = " << value << ", must be " << rule;
    return std::optional<std::string>(s.str());
  };
  if (!(max_frame_offset_s > 0)) return bad("max_frame_offset_s", max_frame_offset_s, "> 0");
  if (candidates_per_keyframe < 1) return bad("candidates_per_keyframe", candidates_per_keyframe, ">= 1");
  if (!(min_predicted_overlap >= 0 && min_predicted_overlap <= 1))
    return bad("min_predicted_overlap", min_predicted_overlap, "in [0, 1]");
  if (!(min_time_separation_s >= 0)) return bad("min_time_separation_s", min_time_separation_s, ">= 0");
  if (!(scene_depth_m >= 0)) return bad("scene_depth_m", scene_depth_m, ">= 0 (0: from the DVL)");
  if (!(prior_sigma_per_m >= 0)) return bad("prior_sigma_per_m", prior_sigma_per_m, ">= 0");
  if (!(prior_sigma_floor_m > 0)) return bad("prior_sigma_floor_m", prior_sigma_floor_m, "> 0");
  if (!(prior_rotation_sigma_rad > 0))
    return bad("prior_rotation_sigma_rad", prior_rotation_sigma_rad, "> 0");
  try {
    std::regex re(topics);
  } catch (const std::regex_error&) {
    return "camera.topics = '" + topics + "' is not a regular expression";
  }
  return registration.check();
}

std::size_t remove_inconsistent_camera_constraints(posegraph::PoseGraph& graph, double max_chi2) {
  auto& constraints = graph.camera_constraints;
  const auto before = constraints.size();
  std::erase_if(constraints, [&](const posegraph::CameraFactor& f) {
    const auto* from = graph.find_pose(f.from);
    const auto* to = graph.find_pose(f.to);
    if (!from || !to) return false;  // the solver names a factor on a missing pose
    const vision::FiveDof now = vision::five_dof_of(geo::relative(from->T_world_body, to->T_world_body));
    Eigen::Matrix<double, 5, 1> r;
    r(0) = std::remainder(f.azimuth_rad - now.azimuth_rad, 2 * M_PI);
    r(1) = f.elevation_rad - now.elevation_rad;
    const Eigen::AngleAxisd d(now.q_from_to.conjugate() * f.q_from_to);
    r.tail<3>() = d.angle() * d.axis();
    return !(r.dot(f.information * r) <= max_chi2);
  });
  return before - constraints.size();
}

FrontendReport& operator+=(FrontendReport& total, const FrontendReport& round) {
  total.camera_frames = std::max(total.camera_frames, round.camera_frames);
  total.camera_candidates += round.camera_candidates;
  total.camera_accepted += round.camera_accepted;
  for (const auto& [why, n] : round.camera_rejections) total.camera_rejections[why] += n;
  total.camera_seconds += round.camera_seconds;
  return total;
}

FrontendReport add_camera_constraints(const std::string& auv_path, posegraph::PoseGraph& graph,
                                      const CameraFrontendOptions& options, KeyPairs* tried) {
  if (auto e = options.check()) throw core::UsageError(*e);
  FrontendReport report;
  if (!options.enabled) return report;
  const auto& poses = graph.poses();
  const KeyframeStamps keyframes = keyframe_stamps(graph);
  if (keyframes.size() < 2) return report;

  const std::regex topics_re(options.topics);
  std::map<std::string, CameraStream> streams;                // by image topic
  std::map<std::string, vision::PinholeCamera> calibrations;  // by camera_base()
  const FrontendScan scan = scan_for_frontend(
      auv_path, kStage, [&](const log::MessageView& view, const ParseMessage& parse_or_throw) {
        const std::string& topic = view.channel->topic;
        const std::string_view schema = view.schema->name;
        if (schema == "foxglove.CameraCalibration" && topic.ends_with("/calibration")) {
          const std::string base = camera_base(topic, "/calibration");
          if (calibrations.contains(base)) return;  // the first one; a camera's intrinsics do not change
          foxglove::CameraCalibration calibration;
          parse_or_throw(calibration);
          try {
            calibrations[base] = vision::PinholeCamera::from_calibration(
                static_cast<int>(calibration.width()), static_cast<int>(calibration.height()),
                {calibration.k().data(), static_cast<std::size_t>(calibration.k_size())},
                {calibration.d().data(), static_cast<std::size_t>(calibration.d_size())});
          } catch (const core::UsageError& e) {
            throw core::InputError(auv_path, view.offset, std::string(kStage) + topic + ": " + e.what());
          }
        } else if (schema == "foxglove.RawImage" && std::regex_search(topic, topics_re)) {
          CameraStream& stream = streams[topic];
          if (stream.frames.empty()) stream.frames.resize(poses.size());
          foxglove::RawImage image;
          parse_or_throw(image);
          const std::uint64_t t = stamp_of(image.timestamp());
          for (const auto& [slot_index, offset] : keyframes_near(keyframes, t, options.max_frame_offset_s)) {
            KeyframeImage& slot = stream.frames[slot_index];
            if (offset < slot.offset_s) {
              if (image.encoding() != "mono8" || image.step() < image.width() ||
                  image.data().size() < static_cast<std::size_t>(image.step()) * image.height())
                throw core::InputError(
                    auv_path, view.offset,
                    std::string(kStage) + topic + ": image is not mono8 of step x height bytes");
              slot = {t, offset, image};
            }
          }
          if (stream.sensor.empty()) stream.sensor = image.frame_id();
        }
      });
  const std::vector<DvlRange>& ranges = scan.dvl_ranges;

  const auto start = std::chrono::steady_clock::now();
  for (auto& [topic, stream] : streams) {
    if (stream.frames.empty()) continue;
    const std::string base = camera_base(topic, "/raw");
    const auto calibration = calibrations.find(base);
    if (calibration == calibrations.end())
      throw core::InputError(auv_path, 0,
                             std::string(kStage) + topic + " has images but no " + base +
                                 "/calibration (foxglove.CameraCalibration)");
    const geo::SensorMounting mounting =
        mounting_for(scan, auv_path, kStage, topic, stream.sensor, "camera", "--camera off");
    const geo::Pose3 T_body_camera = mounting.T_body_sensor();
    const vision::PinholeCamera& camera = calibration->second;
    // SIFT once per keyframe, on first use (a keyframe is registered against several partners).
    std::map<std::size_t, vision::Features> features;
    auto features_of = [&](std::size_t slot) -> const vision::Features& {
      auto it = features.find(slot);
      if (it == features.end())
        it = features
                 .emplace(slot, vision::extract_features(view_of(stream.frames[slot].image),
                                                         options.registration.features))
                 .first;
      return it->second;
    };

    // Distance travelled along the keyframes, for the prior's drift.
    std::vector<double> travelled(keyframes.size(), 0.0);
    for (std::size_t k = 1; k < keyframes.size(); ++k)
      travelled[k] = travelled[k - 1] + (poses[keyframes[k].second].T_world_body.p_m -
                                         poses[keyframes[k - 1].second].T_world_body.p_m)
                                            .norm();
    for (std::size_t a = 0; a < keyframes.size(); ++a) {
      const foxglove::RawImage& image = stream.frames[keyframes[a].second].image;
      if (image.data().empty()) continue;
      if (static_cast<int>(image.width()) != camera.width ||
          static_cast<int>(image.height()) != camera.height)
        throw core::InputError(auv_path, 0,
                               std::string(kStage) + topic + ": a " + std::to_string(image.width()) + " x " +
                                   std::to_string(image.height()) + " image, but " + base +
                                   "/calibration is " + std::to_string(camera.width) + " x " +
                                   std::to_string(camera.height));
      ++report.camera_frames;
    }

    for (std::size_t a = 0; a < keyframes.size(); ++a) {
      const std::size_t slot_a = keyframes[a].second;
      const KeyframeImage& frame_a = stream.frames[slot_a];
      if (frame_a.image.data().empty()) continue;
      const geo::Pose3 T_world_ca = poses[slot_a].T_world_body * T_body_camera;
      const double depth_a =
          options.scene_depth_m > 0 ? options.scene_depth_m : nearest_range(ranges, frame_a.stamp_ns, 2.0);
      std::vector<std::pair<double, std::size_t>>
          partners;  // (overlap, keyframe index), later keyframes only
      for (std::size_t b = a + 1; b < keyframes.size(); ++b) {
        const std::size_t slot_b = keyframes[b].second;
        if (stream.frames[slot_b].image.data().empty()) continue;
        if (seconds_apart(keyframes[a].first, keyframes[b].first) < options.min_time_separation_s) continue;
        if (tried && tried->contains({poses[slot_a].id, poses[slot_b].id})) continue;
        const geo::Pose3 T_world_cb = poses[slot_b].T_world_body * T_body_camera;
        const double overlap = predicted_overlap(camera, T_world_ca.inverse() * T_world_cb, depth_a);
        if (overlap >= options.min_predicted_overlap) partners.emplace_back(overlap, b);
      }
      std::sort(partners.begin(), partners.end(), std::greater<>());
      if (partners.size() > static_cast<std::size_t>(options.candidates_per_keyframe))
        partners.resize(static_cast<std::size_t>(options.candidates_per_keyframe));

      for (const auto& [overlap, b] : partners) {
        const std::size_t slot_b = keyframes[b].second;
        vision::RelativePosePrior prior;
        prior.T_from_to = geo::relative(poses[slot_a].T_world_body, poses[slot_b].T_world_body);
        const double sigma_p =
            options.prior_sigma_floor_m + options.prior_sigma_per_m * (travelled[b] - travelled[a]);
        prior.covariance.setZero();
        prior.covariance.topLeftCorner<3, 3>().diagonal().setConstant(sigma_p * sigma_p);
        prior.covariance.bottomRightCorner<3, 3>().diagonal().setConstant(options.prior_rotation_sigma_rad *
                                                                          options.prior_rotation_sigma_rad);
        vision::RegistrationOptions registration = options.registration;
        if (registration.matching.max_depth_m <= 0) registration.matching.max_depth_m = 3.0 * depth_a;
        ++report.camera_candidates;
        if (tried) tried->insert({poses[slot_a].id, poses[slot_b].id});
        const auto result = vision::register_features(features_of(slot_a), features_of(slot_b), camera,
                                                      mounting, prior, registration);
        if (!result.accepted()) {
          ++report.camera_rejections[vision::to_string(result.status)];
          continue;
        }
        posegraph::CameraFactor factor = *result.factor;
        factor.from = poses[slot_a].id;
        factor.to = poses[slot_b].id;
        factor.kind = posegraph::EdgeKind::kLoopClosure;
        factor.source = {topic + " " + std::to_string(factor.from) + "->" + std::to_string(factor.to), 0};
        graph.camera_constraints.push_back(factor);
        ++report.camera_accepted;
      }
    }
  }
  report.camera_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return report;
}

}  // namespace auvkit::tools
