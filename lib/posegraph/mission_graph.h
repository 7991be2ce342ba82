// A pose graph from a mission's navigation sensors (docs/slam/missions.md): DVL dead reckoning with the
// AHRS attitude gives keyframes and odometry edges; the pressure depth, the AHRS roll and pitch and the
// absolute fixes (USBL, LBL, GNSS) give absolute factors. Plain structs in, PoseGraph out: no protobuf
// (lib/tools/mission_inputs.h reads the structs from an .auv).
//
// Frames (docs/frames.md): world = local NED at the mission origin, body = forward-starboard-down. Every
// sample below is already of the body origin, in body axes (DVL) or world axes (fixes): the reader
// applies the sensors' mountings.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geo/pose.h"
#include "posegraph/graph.h"
#include "posegraph/sighting.h"

namespace auvkit::posegraph {

// Velocity over ground of the body origin, in body axes (the DVL's rotation and lever arm removed).
struct DvlSample {
  std::uint64_t stamp_ns = 0;
  Eigen::Vector3d v_body_mps = Eigen::Vector3d::Zero();
  bool valid = false;      // bottom lock (false: no velocity; the sample is not integrated)
  double sigma_mps = 0.0;  // one-sigma per axis; <= 0: MissionGraphOptions::dvl_sigma_mps
};

// R_world_body = Rz(heading) Ry(pitch) Rx(roll), with the sensor's stated one-sigma uncertainties.
struct AttitudeSample {
  std::uint64_t stamp_ns = 0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double heading_rad = 0.0;
  double roll_sigma_rad = 0.0;  // <= 0: MissionGraphOptions::attitude_sigma_floor_rad
  double pitch_sigma_rad = 0.0;
  double heading_sigma_rad = 0.0;
};

// Depth (world z, down positive) of the body origin: the sensor's lever arm already applied.
struct DepthSample {
  std::uint64_t stamp_ns = 0;
  double depth_m = 0.0;
  double sigma_m = 0.0;  // <= 0: MissionGraphOptions::depth_sigma_m
};

// Absolute position of the body origin in world NED.
struct FixSample {
  std::uint64_t stamp_ns = 0;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // m^2, world NED
  bool has_depth = false;  // z is meaningful (USBL, LBL); false: horizontal only (GNSS)
  std::string source;      // "usbl", "lbl", "gnss", "manual", ... (lower case)
};

// Specific force (what an accelerometer measures: acceleration minus gravity) in body axes, m/s^2: the
// IMU's rotation to the body removed (its lever arm is not: the centripetal terms of a slow vehicle's
// turns are below a tactical IMU's bias, and the gap bridge below removes a constant error).
struct ImuSample {
  std::uint64_t stamp_ns = 0;
  Eigen::Vector3d f_body_mps2 = Eigen::Vector3d::Zero();
};

// Each vector sorted by stamp (build_mission_graph sorts a copy otherwise).
struct MissionInputs {
  std::vector<DvlSample> dvl;
  std::vector<AttitudeSample> attitude;
  std::vector<DepthSample> depth;
  std::vector<FixSample> fixes;
  std::vector<ImuSample> imu;  // one IMU (MissionGraphOptions::imu_gap_bridge)
  // Objects the sonars saw (side-scan detections, tracks), in body axes at their stamps: landmark
  // observations (MissionGraphOptions::use_landmarks).
  std::vector<LandmarkSighting> sightings;
};

struct MissionGraphOptions {
  // A new keyframe after this much travel since the last one, metres; default 5.
  double keyframe_distance_m = 5.0;
  // ... or after this long, seconds; default 10.
  double keyframe_max_interval_s = 10.0;
  // DVL velocity noise, m/s per axis, for samples that state none; default 0.01.
  double dvl_sigma_mps = 0.01;
  // Across a gap without bottom lock (a hull's end, a steep slope) the motion is interpolated between the
  // velocities either side, with this one-sigma velocity error over the whole gap (fully correlated:
  // (sigma T_gap)^2 per axis), so that loop closures can move what the DVL did not measure. m/s; default
  // 0.1.
  double dvl_gap_sigma_mps = 0.1;
  // Bridge a DVL gap with the IMU when its samples cover it: the accelerations a = R_world_body f + g are
  // integrated from the velocity before the gap, and the velocity's drift is removed linearly in time so
  // that it ends on the DVL's velocity after the gap (a constant accelerometer bias, a constant attitude
  // error's gravity leak or a wrong g leave no error); the gap then carries (imu_gap_sigma_mps T_gap)^2
  // instead. Default true (a mission without IMU samples is bridged by interpolation as above).
  bool imu_gap_bridge = true;
  double imu_gap_sigma_mps = 0.03;  // m/s; default 0.03 (see docs/slam/missions.md, "DVL gaps")
  // The largest spacing of IMU samples inside a gap for the bridge to be used, seconds; default 0.1.
  double imu_max_spacing_s = 0.1;
  double gravity_mps2 = 9.80665;  // g in world NED (0, 0, g); default standard gravity
  // Rotation noise of the odometry on top of the two AHRS readings' sigmas, rad/sqrt(s) per axis;
  // default 1e-4 (0.0057 deg/sqrt(s)).
  double heading_random_walk_rad_per_sqrt_s = 1e-4;
  // Used for an attitude sigma the sensor states as 0, rad; default 1e-3.
  double attitude_sigma_floor_rad = 1e-3;
  // Used for a depth sample that states no sigma, metres; default 0.05.
  double depth_sigma_m = 0.05;
  // Used for a fix whose covariance is not positive definite, metres per axis; default 2.
  double fix_default_sigma_m = 2.0;
  // Dead reckoning takes z from the depth sensor (interpolated) instead of integrating the DVL's
  // vertical velocity; default true.
  bool dr_depth_from_sensor = true;
  bool use_depth = true;     // a DepthFactor at each keyframe; default true
  bool use_attitude = true;  // a RollPitchFactor at each keyframe; default true
  bool use_fixes = true;     // a PositionFactor per fix; default true
  // A fix further than this from every DVL sample (outside the DVL's span, in a gap) is skipped,
  // seconds; default 0.5. Otherwise the DVL sample nearest the fix becomes a keyframe.
  double fix_max_time_offset_s = 0.5;
  // Depth and attitude samples further than this from a keyframe give no factor there, seconds;
  // default 0.5.
  double sample_max_time_offset_s = 0.5;

  // ---- landmarks (MissionInputs::sightings; docs/slam/missions.md, "Landmarks")
  // Landmark vertices and observation factors from the sightings; default true.
  bool use_landmarks = true;
  // Association gate: a sighting joins a landmark when the squared Mahalanobis distance of their
  // difference is below the chi-square (3 dof) quantile of this probability; default 0.99 (11.34).
  double landmark_gate_probability = 0.99;
  // Conservative association: when a second landmark is within this much squared Mahalanobis distance
  // of the best one (both inside the gate), the sighting is ambiguous and is dropped (counted), not
  // guessed; default 9 (three sigmas' worth).
  double landmark_ambiguity_margin = 9.0;
  // Growth of the dead reckoning's horizontal one-sigma error per metre travelled, used only to widen
  // the gate between a landmark's last sighting and the next one (revisits after a long run); default
  // 0.02 (2 %: a 1 deg heading error is 1.7 %).
  double landmark_drift_fraction = 0.02;
  // A landmark enters the graph only with at least this many sightings (a single one constrains
  // nothing); default 2.
  int landmark_min_sightings = 2;
  // Floors on an observation's one-sigma in the body frame's horizontal (x, y) and vertical (z) axes,
  // metres: the covariance is raised to at least diag(h^2, h^2, v^2) (flat-seabed model, the highlight
  // vs the object's centre); defaults 0.3 and 0.3.
  double landmark_sigma_floor_horizontal_m = 0.3;
  double landmark_sigma_floor_vertical_m = 0.3;
  // A sighting further than this from every DVL sample is skipped (counted), seconds; default 0.5.
  double sighting_max_time_offset_s = 0.5;

  std::optional<std::string> check() const;
};

// What became of the sightings (MissionGraph::landmarks).
struct LandmarkAssociation {
  std::size_t sightings = 0;           // given
  std::size_t outside_dvl_span = 0;    // skipped: no DVL sample within sighting_max_time_offset_s
  std::size_t by_track = 0;            // joined a landmark by their track id
  std::size_t by_gate = 0;             // joined a landmark by the nearest-neighbour gate
  std::size_t new_landmarks = 0;       // started a landmark (tracked or not)
  std::size_t ambiguous = 0;           // dropped: two landmarks within the ambiguity margin
  std::size_t too_few_sightings = 0;   // sightings of landmarks below landmark_min_sightings
  std::size_t observations = 0;        // LandmarkObservation factors made
  std::size_t landmarks_in_graph = 0;  // landmark vertices made
};

// One landmark vertex of the graph and where it came from.
struct LandmarkInfo {
  Key id = 0;
  std::string class_name;  // the first sighting's class
  std::size_t sightings = 0;
  std::uint64_t first_seen_ns = 0;
  std::uint64_t last_seen_ns = 0;
  std::optional<std::uint64_t> track_id;
};

struct MissionGraph {
  PoseGraph graph{Dimension::k3};
  // T_world_body at every DVL sample, in time order: the initial values of the keyframes.
  std::vector<std::pair<std::uint64_t, geo::Pose3>> dead_reckoning;
  std::size_t keyframes = 0;
  std::size_t fixes_used = 0;
  std::size_t fixes_skipped = 0;               // no DVL sample within fix_max_time_offset_s
  std::size_t fixes_default_covariance = 0;    // covariance replaced by fix_default_sigma_m
  bool dead_reckoning_started_at_fix = false;  // else at the world origin
  std::size_t dvl_gaps = 0;                    // runs of DVL samples without bottom lock, closed by a lock
  std::size_t dvl_gaps_bridged_by_imu = 0;     // of which the IMU bridged (imu_gap_bridge)
  LandmarkAssociation landmarks;
  // Parallel to graph.landmarks().
  std::vector<LandmarkInfo> landmark_info;
  // Per input sighting (input order): the landmark key its observation factor names, nullopt when it
  // gave none (skipped, ambiguous, or its landmark had too few sightings).
  std::vector<std::optional<Key>> sighting_landmark;
};

// Keys are 0..keyframes-1 in time order, then the landmarks (keyframes..); vertex 0 is fixed only when
// no fix is used (the fixes give the gauge otherwise). Each sighting of a landmark in the graph binds a
// keyframe at its nearest DVL sample (like a fix); its observation is moved there along the dead
// reckoning. Association (docs/slam/missions.md): by track id when the sighting has one, otherwise the
// nearest landmark at the dead-reckoned position within the gate, in time order. Throws core::UsageError for
// bad options, core::InputError (file "mission") when there are no DVL or no attitude samples.
MissionGraph build_mission_graph(const MissionInputs& inputs, const MissionGraphOptions& options = {});

// R_world_body at t: slerp between the attitude samples bracketing t, the nearest one outside their
// span. `attitude` sorted by stamp and not empty.
Eigen::Quaterniond attitude_at(const std::vector<AttitudeSample>& attitude, std::uint64_t stamp_ns);

}  // namespace auvkit::posegraph
