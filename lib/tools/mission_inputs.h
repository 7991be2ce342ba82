// The navigation of an .auv mission as posegraph::MissionInputs (docs/slam/missions.md): every
// auvkit.DvlVelocity, auvkit.Attitude, auvkit.Depth and auvkit.PositionFix message (by schema, on any
// topic), moved to the body origin with the sensors' auvkit.mounting.<sensor> records and to world NED
// with the mission origin (auvkit.mission).
#pragma once

#include <string>

#include "posegraph/mission_graph.h"

namespace auvkit::tools {

// Reads the whole file (indexed or not). `notes` (when given) receives one line per thing the reader
// assumed or dropped: a sensor without a mounting record (taken at the body origin), DVL samples
// without bottom lock, fixes without a position. Throws core::InputError naming the file when it has no
// DVL or no attitude messages, no auvkit.mission record while it has fixes, or a message that does not
// parse.
posegraph::MissionInputs read_mission_inputs(const std::string& auv_path, std::string* notes = nullptr);

}  // namespace auvkit::tools
