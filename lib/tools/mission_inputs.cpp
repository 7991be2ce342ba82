#include "tools/mission_inputs.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string_view>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "geo/geodetic.h"
#include "geo/rotation.h"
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

}  // namespace

posegraph::MissionInputs read_mission_inputs(const std::string& auv_path, std::string* notes) {
  // Metadata may come after the messages (an unindexed file has it at the end): keep the parsed
  // messages and convert them once everything is read.
  std::vector<DvlVelocity> dvls;
  std::vector<Attitude> atts;
  std::vector<Depth> depths;
  std::vector<PositionFix> fixes;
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
    if (!msg::parse(view, m))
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
  if (notes) *notes = note;
  return out;
}

}  // namespace auvkit::tools
