#include "tools/frontend_scan.h"

#include <algorithm>
#include <cmath>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "geo/rotation.h"
#include "msg/proto_io.h"
#include "tools/log_io.h"
#include "tools/log_reader.h"

namespace auvkit::tools {

double seconds_apart(std::uint64_t a_ns, std::uint64_t b_ns) {
  return a_ns >= b_ns ? static_cast<double>(a_ns - b_ns) * 1e-9 : static_cast<double>(b_ns - a_ns) * 1e-9;
}

FrontendScan scan_for_frontend(
    const std::string& auv_path, const std::string& stage,
    const std::function<void(const log::MessageView& view, const ParseMessage& parse)>& on_message) {
  FrontendScan scan;
  LogInput input(auv_path);
  FilteredReader::Callbacks callbacks;
  callbacks.metadata = [&](const log::Metadata& record) {
    if (record.name.starts_with(msg::kMountingRecordPrefix)) {
      const auto m = msg::SensorMounting::from_metadata(record.name, record.metadata);
      scan.mountings[m.sensor] = m;
    }
  };
  FilteredReader reader(input, {}, true, callbacks);
  log::MessageView view;
  const ParseMessage parse = [&](google::protobuf::Message& m) {
    if (!msg::parse(view, m))
      throw core::InputError(
          auv_path, view.offset,
          stage + "a " + view.schema->name + " message on " + view.channel->topic + " does not parse");
  };
  while (reader.next(view)) {
    if (!view.schema || !view.channel) continue;
    if (view.schema->name == "auvkit.DvlVelocity") {
      DvlVelocity dvl;
      parse(dvl);
      if (dvl.has_altitude_m() && std::isfinite(dvl.altitude_m()) && dvl.altitude_m() > 0)
        scan.dvl_ranges.push_back({dvl.stamp_ns(), dvl.altitude_m(), dvl.sensor()});
    } else {
      on_message(view, parse);
    }
  }
  std::stable_sort(scan.dvl_ranges.begin(), scan.dvl_ranges.end(),
                   [](const DvlRange& a, const DvlRange& b) { return a.stamp_ns < b.stamp_ns; });
  return scan;
}

geo::SensorMounting mounting_for(const FrontendScan& scan, const std::string& auv_path,
                                 const std::string& stage, const std::string& topic,
                                 const std::string& sensor, const std::string& what,
                                 const std::string& off_flag) {
  const auto it = scan.mountings.find(sensor);
  if (it == scan.mountings.end())
    throw core::InputError(auv_path, 0,
                           stage + topic + ": no auvkit.mounting." + sensor + " record (the " + what +
                               "'s pose on the vehicle: record it with sonar-decode --mounting, or run "
                               "slam-batch mission with " +
                               off_flag + ")");
  const msg::SensorMounting& m = it->second;
  geo::SensorMounting g;
  g.sensor = m.sensor;
  g.lever_arm_body_m = Eigen::Vector3d(m.x_m, m.y_m, m.z_m);
  g.q_body_sensor = geo::from_roll_pitch_yaw(m.roll_rad, m.pitch_rad, m.yaw_rad);
  return g;
}

KeyframeStamps keyframe_stamps(const posegraph::PoseGraph& graph) {
  KeyframeStamps keyframes;
  const auto& poses = graph.poses();
  for (std::size_t s = 0; s < poses.size(); ++s)
    if (poses[s].stamp_ns) keyframes.emplace_back(*poses[s].stamp_ns, s);
  std::sort(keyframes.begin(), keyframes.end());
  return keyframes;
}

std::vector<std::pair<std::size_t, double>> keyframes_near(const KeyframeStamps& keyframes, std::uint64_t t,
                                                           double max_offset_s) {
  std::vector<std::pair<std::size_t, double>> out;
  const auto after = std::lower_bound(keyframes.begin(), keyframes.end(), std::make_pair(t, std::size_t{0}));
  if (after != keyframes.begin()) {
    const auto before = std::prev(after);
    if (const double dt = seconds_apart(before->first, t); dt <= max_offset_s)
      out.emplace_back(before->second, dt);
  }
  if (after != keyframes.end()) {
    if (const double dt = seconds_apart(after->first, t); dt <= max_offset_s)
      out.emplace_back(after->second, dt);
  }
  return out;
}

}  // namespace auvkit::tools
