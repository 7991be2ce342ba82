// EKF submap SLAM over a mission (docs/slam/submaps.md): a chain of EKF-SLAM local submaps
// (ekf_submap.h) joined into a global level map (Tardos et al. 2002 map joining), with loop closures
// between non-consecutive submaps found by JCBB (jcbb.h) and fused only when the two share at least
// min_shared landmarks.
//
// The global map's state is every submap's base pose in world (4-DOF: x, y, z, yaw of a gravity-aligned
// frame) and every landmark in world, with their full covariance. When a submap ends it is joined:
//   B_{k+1} = B_k (+) v_k        (v_k: the vehicle's final pose in submap k)
//   L_world = B_k (+) L_k
// with the covariance by the Jacobians of (+) (submap k is independent of the map until then). Its
// landmarks are then tested against the map's: individually compatible pairs name the candidate
// submaps (the consecutive one, and loop candidates: older submaps whose landmarks can overlap given the
// composed uncertainty); one JCBB over all of them gives the jointly compatible pairings. Pairings with
// the previous submap are always imposed; those with an older submap only when there are at least
// min_shared of them (a loop closure). An imposed pairing is the EKF constraint L_new - L_old = 0
// (noise fusion_sigma_m), after which the newer copy is removed. The constraint corrects every base
// correlated with it, that is the whole chain of relations between the two submaps.
//
// Frames (docs/frames.md): world = local NED at the mission origin; body = forward-starboard-down.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "geo/pose.h"
#include "posegraph/mission_graph.h"
#include "posegraph/sighting.h"
#include "submap/ekf_submap.h"
#include "submap/jcbb.h"

namespace auvkit::submap {

struct SubmapSlamOptions {
  EkfSubmapOptions ekf;  // the local submaps (defaults there)
  // Association between a new submap's landmarks and the global map's; defaults as in JcbbOptions.
  JcbbOptions map_association;
  // An older, non-consecutive submap is fused only when JCBB pairs at least this many of its landmarks
  // with the new submap's; default 3.
  std::size_t min_shared = 3;
  // Noise of the "same landmark" constraint imposed for a pairing, metres; default 0.001 (practically
  // exact; kept > 0 for a positive definite innovation covariance).
  double fusion_sigma_m = 1e-3;
  // x, y (world north, east) of the vehicle at the first DVL sample, metres. nullopt: the first fix's
  // x, y when there are fixes, else (0, 0). Depth comes from the depth sensor (0 without one) and the
  // heading from the AHRS.
  std::optional<Eigen::Vector2d> start_position_m;
  // Depth samples further than this from a DVL sample give no update there, seconds; default 0.5.
  double depth_max_time_offset_s = 0.5;
  // With ekf.smooth: start each submap's backward pass from the global map's final estimate of the
  // submap's end pose and landmarks (so that loop closures and the next submaps correct the poses inside
  // it), instead of from the submap's own final filtered state; default true. Keeps every submap's
  // smoother log until the end of the run (memory: ekf.smooth's cost summed over the mission).
  bool smooth_from_map = true;

  std::optional<std::string> check() const;
};

struct SubmapSummary {
  std::uint64_t start_stamp_ns = 0;
  std::uint64_t end_stamp_ns = 0;
  std::size_t landmarks = 0;          // confirmed landmarks when it was joined
  std::size_t tentative_dropped = 0;  // unconfirmed landmarks dropped (clutter, one-off sightings)
  double end_position_sigma_m = 0.0;  // vehicle horizontal sigma in the submap when it ended
  std::string end_reason;             // "landmarks", "uncertainty" or "end of data"
};

struct MapLandmark {
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // m^2
  std::size_t first_submap = 0;
  std::size_t last_submap = 0;   // the newest submap fused into it
  std::size_t observations = 0;  // sightings over all its submaps
};

struct LoopClosure {
  std::size_t older_submap = 0;
  std::size_t newer_submap = 0;
  std::size_t pairings = 0;  // jointly compatible landmark pairings
  bool fused = false;        // pairings >= min_shared
};

struct SubmapSlamResult {
  // T_world_body at every valid DVL sample: the pose in its submap, smoothed over the whole submap
  // (options.ekf.smooth; filtered otherwise), composed with the submap's base as the global map finally
  // estimates it.
  std::vector<std::pair<std::uint64_t, geo::Pose3>> trajectory;
  // Covariance of each trajectory position, world NED, m^2 (base and in-submap parts; their
  // correlation after a loop closure is left out).
  std::vector<Eigen::Matrix3d> trajectory_position_covariance;
  // The same stamps with the filtered in-submap poses (equal to trajectory when smoothing is off).
  std::vector<std::pair<std::uint64_t, geo::Pose3>> filtered_trajectory;
  std::vector<MapLandmark> landmarks;
  std::vector<SubmapSummary> submaps;
  // Every older submap that had individually compatible landmarks with a new one, with the result.
  std::vector<LoopClosure> loop_candidates;
  std::size_t loop_closures_fused = 0;
  std::size_t local_associations = 0;  // sightings paired with a landmark in their submap
  std::size_t map_associations = 0;    // landmarks merged across submaps (consecutive and loops)
  std::size_t sightings_used = 0;
  std::size_t sightings_outside_dvl = 0;  // before the first or after the last valid DVL sample
  std::size_t dvl_invalid = 0;            // samples without bottom lock (not integrated)

  std::string brief() const;
};

// Runs EKF submap SLAM over the mission's DVL, attitude and depth with the sightings (any order; their
// track ids are ignored: association is JCBB's). Throws core::UsageError for bad options and
// core::InputError (file "mission") when there is no valid DVL sample or no attitude sample, or when a
// sighting has a non-finite position or a covariance that is not positive definite (naming its index).
SubmapSlamResult run_submap_slam(const posegraph::MissionInputs& inputs,
                                 const std::vector<posegraph::LandmarkSighting>& sightings,
                                 const SubmapSlamOptions& options = {});

}  // namespace auvkit::submap
