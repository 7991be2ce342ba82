// The navigation of an .auv mission as posegraph::MissionInputs (docs/slam/missions.md): every
// auvkit.DvlVelocity, auvkit.Attitude, auvkit.Depth and auvkit.PositionFix message (by schema, on any
// topic), moved to the body origin with the sensors' auvkit.mounting.<sensor> records and to world NED
// with the mission origin (auvkit.mission); and the side-scan detections of `detect` (auvkit.Detections)
// as body-frame landmark sightings, with the track ids of `track` (auvkit.Tracks) when present.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "geo/pose.h"
#include "posegraph/mission_graph.h"
#include "posegraph/sighting.h"

namespace auvkit::tools {

// The error model of a side-scan detection's position (docs/slam/missions.md, "Landmarks"): one-sigma
// terms combined in the sonar's level along-track / across-track / down axes.
struct SidescanSightingModel {
  // Slant-range resolution (one sample), metres; <= 0: unknown, then range_sigma_m alone. Filled from
  // the pings by read_mission_inputs; default 0.
  double sample_spacing_m = 0.0;
  // Along-track (horizontal) beam width, rad; <= 0: unknown, beam_width_default_rad is used. Filled from
  // the pings by read_mission_inputs; default 0.
  double beam_width_along_rad = 0.0;
  // Used when the sonar states no beam width, rad; default 0.0175 (1 deg).
  double beam_width_default_rad = 0.0175;
  // Where on the object the detection falls (the highlight of its near face, not its centre), one sigma
  // along range and along track, metres; default 0.25.
  double object_extent_sigma_m = 0.25;
  // The altitude's one-sigma on top of the altimeter's stated one: the flat-seabed model's error
  // (slope, ripples, the object's own height), metres; default 0.3.
  double seabed_relief_sigma_m = 0.3;

  std::optional<std::string> check() const;
};

// A side-scan detection in the body frame. The sample at slant range r on side s (+1 starboard, -1
// port: the sign of bearing_rad) lies on a flat seabed altitude_m below the sonar, in the sonar's
// zero-Doppler plane (georef::sidescan_point_world), with the vehicle's attitude q_world_body at the
// ping and the mounting T_body_sonar:
//   p_body = R_world_body^T sidescan_point_world([q_world_body, 0] T_body_sonar, h, s, r)
// Covariance (level axes a = along, c = across toward the side, d = down; g = sqrt(r^2 - h^2)):
//   var_a = (beam r)^2 / 12 + e^2,   var_r = spacing^2 / 12 + e^2,   var_h = altitude_sigma^2 + relief^2
//   [c, d] = J diag(var_r, var_h) J^T,  J = [[r/g, -h/g], [0, 1]]
// rotated into body axes. Throws core::InputError (file "sighting") when r <= h (the water column) or
// a value is not finite; the readers catch it and count the detection.
posegraph::LandmarkSighting sidescan_sighting(double slant_range_m, double bearing_rad, double altitude_m,
                                              double altitude_sigma_m, const Eigen::Quaterniond& q_world_body,
                                              const geo::Pose3& T_body_sonar,
                                              const SidescanSightingModel& model);

struct MissionReadOptions {
  // Read side-scan detections into MissionInputs::sightings; default true.
  bool sightings = true;
  // auvkit.Detections topics read (ECMAScript regex, searched); default "/highlight_shadow$" (the
  // side-scan highlight/shadow detector; the cascade finds the same objects: both would count twice).
  std::string detections_regex = "/highlight_shadow$";
  // Take track ids from auvkit.Tracks (Track.detection_ids of confirmed, not-moving tracks) so that
  // association follows the tracker; default true.
  bool tracks = true;
  // A detection whose ping has no altitude within this time (auvkit.Altitude, else the ping's own
  // bottom track) is skipped and counted, seconds; default 1.
  double altitude_max_offset_s = 1.0;
  SidescanSightingModel model;

  std::optional<std::string> check() const;
};

// Reads the whole file (indexed or not). `notes` (when given) receives one line per thing the reader
// assumed or dropped: a sensor without a mounting record (taken at the body origin), DVL samples
// without bottom lock, fixes without a position, detections without altitude or in the water column.
// Throws core::InputError naming the file when it has no DVL or no attitude messages, no auvkit.mission
// record while it has fixes, or a message that does not parse; core::UsageError for bad options.
posegraph::MissionInputs read_mission_inputs(const std::string& auv_path, std::string* notes = nullptr,
                                             const MissionReadOptions& options = {});

}  // namespace auvkit::tools
