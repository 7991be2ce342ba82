#include "tools/mission_inputs.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string_view>

#include "auvkit/detection.pb.h"
#include "auvkit/nav.pb.h"
#include "auvkit/sonar.pb.h"
#include "auvkit/track.pb.h"
#include "core/error.h"
#include "geo/geodetic.h"
#include "geo/rotation.h"
#include "georef/georef.h"
#include "msg/metadata.h"
#include "msg/proto_io.h"
#include "tools/log_io.h"
#include "tools/log_reader.h"

namespace auvkit::tools {
namespace {

constexpr const char* kStage = "mission inputs: ";

// T_body_sensor of a mounting record: p_body = R_body_sensor p_sensor + (x, y, z).
struct Mount {
  Eigen::Quaterniond q_body_sensor = Eigen::Quaterniond::Identity();
  Eigen::Vector3d r_body_m = Eigen::Vector3d::Zero();
};

Mount mount_of(const msg::SensorMounting& m) {
  return {geo::from_roll_pitch_yaw(m.roll_rad, m.pitch_rad, m.yaw_rad), Eigen::Vector3d(m.x_m, m.y_m, m.z_m)};
}

template <class Sample>
void sort_by_stamp(std::vector<Sample>& v) {
  std::stable_sort(v.begin(), v.end(),
                   [](const Sample& a, const Sample& b) { return a.stamp_ns < b.stamp_ns; });
}

std::string lower_source(PositionFix::Source s) {
  switch (s) {
    case PositionFix::SOURCE_GNSS:
      return "gnss";
    case PositionFix::SOURCE_USBL:
      return "usbl";
    case PositionFix::SOURCE_LBL:
      return "lbl";
    case PositionFix::SOURCE_MANUAL:
      return "manual";
    case PositionFix::SOURCE_TERRAIN:
      return "terrain";
    default:
      return "unknown";
  }
}

// A scalar time series (altitude) interpolated linearly between samples at most 2 max_offset_s apart,
// else the nearest sample within max_offset_s.
struct ScalarSample {
  std::uint64_t stamp_ns = 0;
  double value = 0.0;
  double sigma = 0.0;
};
std::optional<ScalarSample> scalar_at(const std::vector<ScalarSample>& v, std::uint64_t t,
                                      double max_offset_s) {
  if (v.empty()) return std::nullopt;
  auto it = std::lower_bound(v.begin(), v.end(), t,
                             [](const ScalarSample& s, std::uint64_t x) { return s.stamp_ns < x; });
  auto dt = [](std::uint64_t a, std::uint64_t b) {
    return a >= b ? static_cast<double>(a - b) * 1e-9 : static_cast<double>(b - a) * 1e-9;
  };
  if (it != v.end() && it != v.begin()) {
    const auto& a = *(it - 1);
    const auto& b = *it;
    const double span = dt(b.stamp_ns, a.stamp_ns);
    if (span > 0 && span <= 2 * max_offset_s) {
      const double s = dt(t, a.stamp_ns) / span;
      return ScalarSample{t, (1 - s) * a.value + s * b.value, std::max(a.sigma, b.sigma)};
    }
  }
  const ScalarSample* best = nullptr;
  if (it != v.end()) best = &*it;
  if (it != v.begin() && (!best || dt(t, (it - 1)->stamp_ns) < dt(best->stamp_ns, t))) best = &*(it - 1);
  if (!best || dt(best->stamp_ns, t) > max_offset_s) return std::nullopt;
  return *best;
}

// What the reader keeps of a side-scan topic's pings: the bottom track per ping and the geometry of
// the first ping (per side).
struct PingTrack {
  std::vector<ScalarSample> altitude;  // the ping's own bottom track, when it has one
  double sample_spacing_m = 0.0;
  double beam_width_along_rad = 0.0;
};

}  // namespace

std::optional<std::string> SidescanSightingModel::check() const {
  auto fmt = [](const char* name, double v, const char* rule) {
    std::ostringstream s;
    s << "sighting." << name << " = " << v << ", must be " << rule;
    return s.str();
  };
  auto non_negative = [](double v) { return std::isfinite(v) && v >= 0; };
  if (!std::isfinite(sample_spacing_m)) return fmt("sample_spacing_m", sample_spacing_m, "finite");
  if (!std::isfinite(beam_width_along_rad))
    return fmt("beam_width_along_rad", beam_width_along_rad, "finite");
  if (!(beam_width_default_rad > 0 && beam_width_default_rad < 1))
    return fmt("beam_width_default_rad", beam_width_default_rad, "in (0, 1)");
  if (!non_negative(object_extent_sigma_m))
    return fmt("object_extent_sigma_m", object_extent_sigma_m, ">= 0");
  if (!non_negative(seabed_relief_sigma_m))
    return fmt("seabed_relief_sigma_m", seabed_relief_sigma_m, ">= 0");
  return std::nullopt;
}

std::optional<std::string> MissionReadOptions::check() const {
  if (!std::isfinite(altitude_max_offset_s) || altitude_max_offset_s < 0) {
    std::ostringstream s;
    s << "mission.altitude_max_offset_s = " << altitude_max_offset_s << ", must be >= 0";
    return s.str();
  }
  try {
    std::regex re(detections_regex);
  } catch (const std::regex_error& e) {
    return "mission.detections_regex = " + detections_regex + ", not a regular expression: " + e.what();
  }
  return model.check();
}

posegraph::LandmarkSighting sidescan_sighting(double r, double bearing_rad, double h, double altitude_sigma_m,
                                              const Eigen::Quaterniond& q_world_body,
                                              const geo::Pose3& T_body_sonar,
                                              const SidescanSightingModel& m) {
  auto fail = [](const std::string& what) { throw core::InputError("sighting", std::nullopt, what); };
  if (!std::isfinite(r) || !std::isfinite(bearing_rad) || !std::isfinite(h) ||
      !std::isfinite(altitude_sigma_m) || !q_world_body.coeffs().allFinite())
    fail("side-scan detection: range, bearing, altitude or attitude not finite");
  if (h <= 0) fail("side-scan detection: altitude " + std::to_string(h) + " m, must be > 0");
  const int side = bearing_rad >= 0 ? 1 : -1;
  geo::Pose3 T_world_body0;  // the vehicle's attitude at the body origin: only directions matter here
  T_world_body0.q = q_world_body.normalized();
  const geo::Pose3 T_world_sonar = T_world_body0 * T_body_sonar;
  const auto p_world = georef::sidescan_point_world(T_world_sonar, h, side, r);
  if (!p_world || r <= h)
    fail("side-scan detection at slant range " + std::to_string(r) + " m is not beyond the altitude " +
         std::to_string(h) + " m (water column)");
  posegraph::LandmarkSighting out;
  out.p_body_m = T_world_body0.q.conjugate() * *p_world;

  // Level axes at the sonar: a = its boresight on the horizontal, c = across toward the side, d = down.
  const Eigen::Vector3d boresight = T_world_sonar.rotate(Eigen::Vector3d::UnitX());
  Eigen::Vector3d a(boresight.x(), boresight.y(), 0.0);
  if (a.norm() < 1e-6) fail("side-scan detection: the sonar's boresight is vertical");
  a.normalize();
  const Eigen::Vector3d d = Eigen::Vector3d::UnitZ();
  const Eigen::Vector3d c = side * d.cross(a);
  const double g = std::sqrt(r * r - h * h);
  const double beam = m.beam_width_along_rad > 0 ? m.beam_width_along_rad : m.beam_width_default_rad;
  const double e2 = m.object_extent_sigma_m * m.object_extent_sigma_m;
  const double var_a = beam * r * beam * r / 12.0 + e2;
  const double spacing = std::max(0.0, m.sample_spacing_m);
  const double var_r = spacing * spacing / 12.0 + e2;
  const double var_h =
      altitude_sigma_m * altitude_sigma_m + m.seabed_relief_sigma_m * m.seabed_relief_sigma_m;
  Eigen::Matrix2d J;
  J << r / g, -h / g, 0.0, 1.0;
  const Eigen::Matrix2d Ccd = J * Eigen::Vector2d(var_r, var_h).asDiagonal() * J.transpose();
  Eigen::Matrix3d C_level = Eigen::Matrix3d::Zero();
  C_level(0, 0) = var_a;
  C_level.bottomRightCorner<2, 2>() = Ccd;
  Eigen::Matrix3d M;
  M.col(0) = a;
  M.col(1) = c;
  M.col(2) = d;
  const Eigen::Matrix3d R_body_world = T_world_body0.q.conjugate().toRotationMatrix();
  const Eigen::Matrix3d C_world = M * C_level * M.transpose();
  out.covariance = R_body_world * C_world * R_body_world.transpose();
  out.covariance = 0.5 * (out.covariance + out.covariance.transpose());
  return out;
}

posegraph::MissionInputs read_mission_inputs(const std::string& auv_path, std::string* notes,
                                             const MissionReadOptions& options) {
  if (auto e = options.check()) throw core::UsageError(*e);
  const std::regex detections_re(options.detections_regex);
  std::vector<std::pair<std::string, Detections>> detections;  // (topic, message)
  std::vector<Tracks> tracks;
  std::vector<Altitude> altitudes;
  std::map<std::string, PingTrack> pings;  // by topic
  // Metadata may come after the messages (an unindexed file has it at the end): keep the parsed
  // messages and convert them once everything is read.
  std::vector<DvlVelocity> dvls;
  std::vector<Attitude> atts;
  std::vector<Depth> depths;
  std::vector<PositionFix> fixes;
  std::vector<Imu> imus;
  std::optional<msg::MissionMetadata> mission;
  std::map<std::string, Mount, std::less<>> mounts;

  LogInput input(auv_path);
  FilteredReader::Callbacks callbacks;
  callbacks.metadata = [&](const log::Metadata& record) {
    if (record.name == msg::kMissionRecord) {
      mission = msg::MissionMetadata::from_metadata(record.metadata);
    } else if (record.name.starts_with(msg::kMountingRecordPrefix)) {
      const auto m = msg::SensorMounting::from_metadata(record.name, record.metadata);
      mounts[m.sensor] = mount_of(m);
      if (!m.frame_id.empty()) mounts[m.frame_id] = mount_of(m);
    }
  };
  FilteredReader reader(input, {}, true, callbacks);
  log::MessageView view;
  auto parse_or_throw = [&](google::protobuf::Message& m) {
    bool parsed = false;
    try {
      parsed = msg::parse(view, m);
    } catch (const core::InputError& e) {
      // msg::parse names the topic; the user needs the file too.
      throw core::InputError(auv_path, view.offset, std::string(kStage) + e.what());
    }
    if (!parsed)
      throw core::InputError(auv_path, view.offset,
                             std::string(kStage) + "a " + view.schema->name + " message on " +
                                 view.channel->topic + " does not parse");
  };
  while (reader.next(view)) {
    if (!view.schema || !view.channel) continue;
    const std::string_view schema = view.schema->name;
    if (schema == "auvkit.DvlVelocity") {
      parse_or_throw(dvls.emplace_back());
    } else if (schema == "auvkit.Attitude") {
      parse_or_throw(atts.emplace_back());
    } else if (schema == "auvkit.Depth") {
      parse_or_throw(depths.emplace_back());
    } else if (schema == "auvkit.PositionFix") {
      parse_or_throw(fixes.emplace_back());
    } else if (schema == "auvkit.Imu") {
      parse_or_throw(imus.emplace_back());
    } else if (!options.sightings) {
      continue;
    } else if (schema == "auvkit.Detections" && std::regex_search(view.channel->topic, detections_re)) {
      detections.emplace_back(view.channel->topic, Detections{});
      parse_or_throw(detections.back().second);
    } else if (schema == "auvkit.Tracks" && options.tracks) {
      parse_or_throw(tracks.emplace_back());
    } else if (schema == "auvkit.Altitude") {
      parse_or_throw(altitudes.emplace_back());
    } else if (schema == "auvkit.SidescanPing") {
      SidescanPing ping;
      parse_or_throw(ping);
      PingTrack& track = pings[view.channel->topic];
      if (ping.has_altitude_m() && std::isfinite(ping.altitude_m()) && ping.altitude_m() > 0)
        track.altitude.push_back({ping.stamp_ns(), ping.altitude_m(), 0.0});
      if (track.sample_spacing_m <= 0) {
        for (const auto& ch : ping.channels()) {
          if (ch.sample_rate_hz() > 0 && ping.sound_speed_mps() > 0)
            track.sample_spacing_m = ping.sound_speed_mps() / (2 * ch.sample_rate_hz());
          if (ch.beam_width_horizontal_rad() > 0) track.beam_width_along_rad = ch.beam_width_horizontal_rad();
        }
      }
    }
  }
  std::string note;
  auto add_note = [&](const std::string& line) { note += line + "\n"; };
  if (auto d = reader.damage())
    add_note("the file is damaged " + log::to_string(*d) + ": navigation after it is not read");
  if (dvls.empty())
    throw core::InputError(auv_path, std::nullopt, std::string(kStage) + "no auvkit.DvlVelocity messages");
  if (atts.empty())
    throw core::InputError(auv_path, std::nullopt, std::string(kStage) + "no auvkit.Attitude messages");

  std::map<std::string, bool> noted_unmounted;
  auto mount_for = [&](const std::string& sensor, const std::string& frame_id) -> Mount {
    if (auto it = mounts.find(sensor); it != mounts.end()) return it->second;
    if (auto it = mounts.find(frame_id); it != mounts.end()) return it->second;
    if (!noted_unmounted[sensor]) {
      noted_unmounted[sensor] = true;
      add_note("sensor " + sensor + " has no auvkit.mounting record: taken at the body origin, body axes");
    }
    return {};
  };

  posegraph::MissionInputs out;
  // Attitude first: the other sensors' lever arms need R_world_body.
  for (const auto& a : atts) {
    posegraph::AttitudeSample s;
    s.stamp_ns = a.stamp_ns();
    s.roll_rad = a.roll_rad();
    s.pitch_rad = a.pitch_rad();
    s.heading_rad = a.heading_rad();
    if (!a.frame_id().empty() && a.frame_id() != "body") {
      // The attitude of the sensor's axes: R_world_body = R_world_sensor R_body_sensor^T.
      const Mount m = mount_for(a.sensor(), a.frame_id());
      const Eigen::Quaterniond q = geo::from_roll_pitch_yaw(a.roll_rad(), a.pitch_rad(), a.heading_rad()) *
                                   m.q_body_sensor.conjugate();
      const auto rpy = geo::roll_pitch_yaw(q);
      s.roll_rad = rpy.roll_rad;
      s.pitch_rad = rpy.pitch_rad;
      s.heading_rad = rpy.yaw_rad;
    }
    s.roll_sigma_rad = a.roll_stddev_rad();
    s.pitch_sigma_rad = a.pitch_stddev_rad();
    s.heading_sigma_rad = a.heading_stddev_rad();
    out.attitude.push_back(s);
  }
  sort_by_stamp(out.attitude);
  if (std::any_of(atts.begin(), atts.end(),
                  [](const Attitude& a) { return a.heading_reference() == Attitude::HEADING_MAGNETIC; }))
    add_note("some headings are magnetic: used as they are (no declination applied)");

  // DVL: v_dvl = R_dvl_body (v_body + w x r), so v_body = R_body_dvl v_dvl - w x r, with the body rate
  // w from the attitude's central difference over +-0.1 s.
  std::size_t no_lock = 0;
  for (const auto& d : dvls) {
    posegraph::DvlSample s;
    s.stamp_ns = d.stamp_ns();
    s.valid = d.velocity_valid() && d.lock() != DvlVelocity::LOCK_NONE && d.has_velocity_mps();
    if (!s.valid) ++no_lock;
    const Mount m = mount_for(d.sensor(), d.frame_id());
    const Eigen::Vector3d v_dvl(d.velocity_mps().x(), d.velocity_mps().y(), d.velocity_mps().z());
    constexpr std::uint64_t kHalfStep_ns = 100'000'000;
    const std::uint64_t t0 = s.stamp_ns > kHalfStep_ns ? s.stamp_ns - kHalfStep_ns : 0;
    const std::uint64_t t1 = s.stamp_ns + kHalfStep_ns;
    const Eigen::AngleAxisd dq(posegraph::attitude_at(out.attitude, t0).conjugate() *
                               posegraph::attitude_at(out.attitude, t1));
    const Eigen::Vector3d w_body = dq.axis() * dq.angle() / ((t1 - t0) * 1e-9);
    s.v_body_mps = m.q_body_sensor * v_dvl - w_body.cross(m.r_body_m);
    if (d.figure_of_merit_mps() > 0) {
      s.sigma_mps = d.figure_of_merit_mps();
    } else if (d.velocity_covariance_size() == 9) {
      s.sigma_mps =
          std::sqrt(std::max({d.velocity_covariance(0), d.velocity_covariance(4), d.velocity_covariance(8)}));
    }
    out.dvl.push_back(s);
  }
  sort_by_stamp(out.dvl);
  if (no_lock > 0) add_note(std::to_string(no_lock) + " DVL samples without bottom lock (not integrated)");

  // IMU: the specific force in body axes, f_body = R_body_imu f_imu, from the first IMU sensor only (a
  // second one would interleave its own biases).
  if (!imus.empty()) {
    const std::string sensor = imus.front().sensor();
    std::size_t other = 0, unusable = 0;
    for (const auto& m : imus) {
      if (m.sensor() != sensor) {
        ++other;
        continue;
      }
      const auto& f = m.linear_acceleration_mps2();
      const Eigen::Vector3d f_imu(f.x(), f.y(), f.z());
      if (!m.has_linear_acceleration_mps2() || !f_imu.allFinite()) {
        ++unusable;  // a hole in the samples: a gap across it is interpolated instead of bridged
        continue;
      }
      const Mount mount = mount_for(m.sensor(), m.frame_id());
      out.imu.push_back({m.stamp_ns(), mount.q_body_sensor * f_imu});
    }
    sort_by_stamp(out.imu);
    if (other > 0)
      add_note(std::to_string(other) + " IMU samples of other sensors than " + sensor + " not used");
    if (unusable > 0)
      add_note(std::to_string(unusable) + " IMU samples of " + sensor +
               " without a finite specific force (not used)");
  }

  // Depth of the sensor origin = z_body + (R_world_body r)_z.
  for (const auto& d : depths) {
    posegraph::DepthSample s;
    s.stamp_ns = d.stamp_ns();
    const Mount m = mount_for(d.sensor(), d.frame_id());
    s.depth_m = d.depth_m() - (posegraph::attitude_at(out.attitude, s.stamp_ns) * m.r_body_m).z();
    s.sigma_m = d.depth_stddev_m();
    out.depth.push_back(s);
  }
  sort_by_stamp(out.depth);

  // Fixes: geodetic -> world NED, then the antenna's / transponder's lever arm off: p_body = p - R r.
  if (!fixes.empty() && !mission)
    throw core::InputError(
        auv_path, std::nullopt,
        std::string(kStage) + "position fixes but no auvkit.mission record (no world origin)");
  std::size_t no_position = 0;
  if (mission) {
    const geo::LocalFrame world({mission->origin_lat_deg, mission->origin_lon_deg, mission->origin_height_m});
    for (const auto& f : fixes) {
      if (f.fix_type() == PositionFix::FIX_NONE || !std::isfinite(f.latitude_deg()) ||
          !std::isfinite(f.longitude_deg()) || geo::check({f.latitude_deg(), f.longitude_deg(), 0.0})) {
        ++no_position;  // LBL ranges without a solution, or a corrupt position
        continue;
      }
      posegraph::FixSample s;
      s.stamp_ns = f.stamp_ns();
      s.source = lower_source(f.source());
      Eigen::Vector3d p =
          world.to_ned({f.latitude_deg(), f.longitude_deg(), f.has_height_m() ? f.height_m() : 0.0});
      s.has_depth = f.has_depth_m();
      // An acoustic fix's depth is below the sea surface, which the world z measures (to centimetres
      // within a few km of the origin, docs/frames.md).
      if (s.has_depth) p.z() = f.depth_m();
      const Mount m = mount_for(f.sensor(), f.frame_id());
      s.p_world_m = p - posegraph::attitude_at(out.attitude, s.stamp_ns) * m.r_body_m;
      // covariance_ned is in the NED plane at the fix: the same axes as world NED near the origin.
      if (f.covariance_ned_size() == 9)
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) s.covariance(r, c) = f.covariance_ned(3 * r + c);
      out.fixes.push_back(s);
    }
  }
  sort_by_stamp(out.fixes);
  if (no_position > 0) add_note(std::to_string(no_position) + " fixes without a position (skipped)");

  // Side-scan detections -> body-frame sightings (sidescan_sighting), at each detection's source ping.
  if (!detections.empty()) {
    // Altitude of the altimeter with the most samples, moved to each sonar below (lever arms).
    std::map<std::string, std::vector<ScalarSample>> by_altimeter;
    std::map<std::string, std::string> altimeter_frame;
    for (const auto& a : altitudes) {
      if (!a.valid() || !std::isfinite(a.altitude_m()) || a.altitude_m() <= 0) continue;
      by_altimeter[a.sensor()].push_back({a.stamp_ns(), a.altitude_m(), a.altitude_stddev_m()});
      altimeter_frame[a.sensor()] = a.frame_id();
    }
    std::string altimeter;
    for (auto& [name, v] : by_altimeter) {
      sort_by_stamp(v);
      if (altimeter.empty() || v.size() > by_altimeter[altimeter].size()) altimeter = name;
    }
    const std::vector<ScalarSample> no_samples;
    const std::vector<ScalarSample>& alt = altimeter.empty() ? no_samples : by_altimeter[altimeter];
    const Mount alt_mount = altimeter.empty() ? Mount{} : mount_for(altimeter, altimeter_frame[altimeter]);
    for (auto& [topic, track] : pings) sort_by_stamp(track.altitude);

    // Track ids: every detection a confirmed, fixed track took, by (sensor, detection id).
    std::set<std::uint64_t> confirmed, moving;
    for (const auto& m : tracks)
      for (const auto& t : m.tracks()) {
        if (t.status() == Track::STATUS_CONFIRMED) confirmed.insert(t.id());
        if (t.motion() == Track::MOTION_MOVING) moving.insert(t.id());
      }
    std::map<std::pair<std::string, std::uint64_t>, std::uint64_t> track_of;
    for (const auto& m : tracks)
      for (const auto& t : m.tracks())
        if (confirmed.count(t.id()) && !moving.count(t.id()))
          for (const auto id : t.detection_ids()) track_of[{m.sensor(), id}] = t.id();

    std::size_t not_sidescan = 0, no_altitude = 0, unplaced = 0, tracked = 0;
    for (const auto& [topic, dm] : detections) {
      if (!dm.detector().starts_with("sss.")) {
        not_sidescan += static_cast<std::size_t>(dm.detections_size());
        continue;
      }
      const Mount sonar = mount_for(dm.sensor(), "");
      geo::Pose3 T_body_sonar;
      T_body_sonar.q = sonar.q_body_sensor;
      T_body_sonar.p_m = sonar.r_body_m;
      SidescanSightingModel model = options.model;
      const PingTrack* ping_track = nullptr;
      if (auto it = pings.find(dm.source_topic()); it != pings.end()) {
        ping_track = &it->second;
        if (model.sample_spacing_m <= 0) model.sample_spacing_m = ping_track->sample_spacing_m;
        if (model.beam_width_along_rad <= 0) model.beam_width_along_rad = ping_track->beam_width_along_rad;
      }
      for (const auto& d : dm.detections()) {
        const std::uint64_t t = d.source_stamp_ns() != 0 ? d.source_stamp_ns() : dm.stamp_ns();
        const Eigen::Quaterniond q = posegraph::attitude_at(out.attitude, t);
        // Altitude of the sonar: the altimeter's, moved by the two lever arms' vertical difference
        //   h_sonar = h_alt + (R r_alt)_z - (R r_sonar)_z
        // else the ping's own bottom track.
        std::optional<ScalarSample> h;
        if (auto a = scalar_at(alt, t, options.altitude_max_offset_s)) {
          h = a;
          h->value += (q * alt_mount.r_body_m).z() - (q * sonar.r_body_m).z();
        } else if (ping_track) {
          h = scalar_at(ping_track->altitude, t, options.altitude_max_offset_s);
        }
        if (!h) {
          ++no_altitude;
          continue;
        }
        posegraph::LandmarkSighting sg;
        try {
          sg = sidescan_sighting(d.range_m(), d.bearing_rad(), h->value, std::max(0.0, h->sigma), q,
                                 T_body_sonar, model);
        } catch (const core::InputError&) {
          ++unplaced;  // the water column or a corrupt value: counted in the notes
          continue;
        }
        sg.stamp_ns = t;
        sg.source = topic;
        sg.detection_id = d.id();
        sg.class_name = d.class_name();
        if (auto it = track_of.find({dm.sensor(), d.id()}); it != track_of.end()) {
          sg.track_id = it->second;
          ++tracked;
        }
        out.sightings.push_back(sg);
      }
    }
    sort_by_stamp(out.sightings);
    if (not_sidescan > 0)
      add_note(std::to_string(not_sidescan) + " detections of other than side-scan detectors (not read)");
    if (no_altitude > 0)
      add_note(std::to_string(no_altitude) +
               " side-scan detections without an altitude (no auvkit.Altitude or ping bottom track within " +
               std::to_string(options.altitude_max_offset_s) + " s): skipped");
    if (unplaced > 0)
      add_note(std::to_string(unplaced) +
               " side-scan detections in the water column or with non-finite values: skipped");
    if (!tracks.empty())
      add_note(std::to_string(tracked) + " of " + std::to_string(out.sightings.size()) +
               " sightings carry a track id");
  }
  if (notes) *notes = note;
  return out;
}

}  // namespace auvkit::tools
