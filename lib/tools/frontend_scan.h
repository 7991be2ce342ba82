// What the mission front ends (mission_frontends.h's camera, mission_sonar.h's imaging sonar) read besides
// their own frames, in the one pass each makes over a mission file: the sensors' mounting records, the
// DVL's range to its lock target (the scene's distance), and which keyframe a frame belongs to.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "geo/mounting.h"
#include "log/records.h"
#include "msg/metadata.h"
#include "posegraph/graph.h"

namespace google::protobuf {
class Message;
}

namespace auvkit::tools {

// |b - a| in seconds.
double seconds_apart(std::uint64_t a_ns, std::uint64_t b_ns);

// The DVL's range to its lock target (auvkit.DvlVelocity.altitude_m, along the DVL's z axis).
struct DvlRange {
  std::uint64_t stamp_ns = 0;
  double range_m = 0.0;
  std::string sensor;
};

struct FrontendScan {
  std::map<std::string, msg::SensorMounting> mountings;  // by sensor
  std::vector<DvlRange> dvl_ranges;                      // sorted by stamp (log order is not stamp order)
};

// Parses the message in view into m, or throws core::InputError naming the file, the offset, the schema
// and the topic.
using ParseMessage = std::function<void(google::protobuf::Message& m)>;

// Reads auv_path once: mounting records and DVL ranges into the result, every other message (with a
// schema and a channel) to on_message. `stage` ("camera front end: ") starts every error message. A
// damaged file gives what was before the damage (the caller reports the damage: it read the same file).
FrontendScan scan_for_frontend(
    const std::string& auv_path, const std::string& stage,
    const std::function<void(const log::MessageView& view, const ParseMessage& parse)>& on_message);

// The sensor's mounting, or core::InputError naming the file and the missing record, and how to mend the
// file or the run: `what` names the sensor kind ("camera"), `off_flag` the option that leaves it out.
geo::SensorMounting mounting_for(const FrontendScan& scan, const std::string& auv_path,
                                 const std::string& stage, const std::string& topic,
                                 const std::string& sensor, const std::string& what,
                                 const std::string& off_flag);

// The graph's poses with stamps, as (stamp, slot in graph.poses()) sorted by stamp.
using KeyframeStamps = std::vector<std::pair<std::uint64_t, std::size_t>>;
KeyframeStamps keyframe_stamps(const posegraph::PoseGraph& graph);

// The keyframes (at most the one before and the one after) within max_offset_s of t, as (slot, offset s).
std::vector<std::pair<std::size_t, double>> keyframes_near(const KeyframeStamps& keyframes, std::uint64_t t,
                                                           double max_offset_s);

}  // namespace auvkit::tools
