// Sonar loop closures from a mission's imaging sonar (docs/slam/frontends.md, "Sonar loop closures in
// missions"): every keyframe of the navigation graph gets the forward-looking-sonar frame nearest in time;
// its feature points (detect's extraction, lib/detect/sonar_features.h) are placed on the local plane (the
// seabed at the DVL's altitude, or a hull at a standoff; lib/frontend/sonar_points.h) in the keyframe's
// level frame. Pairs of keyframes whose fans' footprints overlap at the current estimate, the k most
// overlapping partners of each, are registered with NDT (lib/frontend/ndt.h); an accepted registration that
// also agrees with the navigation's prediction becomes a 3-DOF PlanarFactor loop closure. The caller solves
// again, as for the camera (mission_frontends.h).
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <string>

#include "detect/sonar_features.h"
#include "frontend/ndt.h"
#include "frontend/sonar_points.h"
#include "posegraph/graph.h"
#include "tools/mission_frontends.h"

namespace auvkit::tools {

// NDT as the mission front end runs it: FLS frames of a seabed carry fewer features than the library's
// synthetic hull scene its defaults were measured on (docs/slam/frontends.md).
frontend::NdtOptions mission_ndt_defaults();
// Feature extraction on FLS polar images for registration.
detect::FeatureOptions mission_sonar_feature_defaults();

struct SonarFrontendOptions {
  bool enabled = true;  // default true (a mission without FLS frames adds nothing)
  // auvkit.ImagingPing topics (regex, searched). Default ^/sonar/fls/.
  std::string topics = "^/sonar/fls/";
  // Where the returns are assumed to lie: "seabed" (below the vehicle at its altitude) or "hull" (above
  // it at a standoff). Default "seabed".
  std::string plane = "seabed";
  // Seabed: the altitude of the body origin, m; 0: the DVL's range at the frame plus the DVL's lever arm
  // below the body origin (its mounting record). Default 0.
  double altitude_m = 0.0;
  // Hull: the distance of the hull above the body origin, m; 0: the DVL's range (the DVL locks on the
  // hull). Default 0.
  double standoff_m = 0.0;
  // The DVL range used for the plane is the median of its samples within this of the frame, s: the fan
  // sees the seabed 10-30 m ahead, so the range under the vehicle at one instant (rough seabed, a rock)
  // misplaces the whole frame (0.3 m of altitude is 0.7 m of ground range at a 24 deg grazing angle).
  // > 0. Default 10.
  double range_window_s = 10.0;
  // A keyframe's sonar frame is the nearest within this, s; default 0.5. The frame's points are moved
  // into the keyframe's level frame along the estimate interpolated between the keyframes.
  double max_frame_offset_s = 0.5;
  int candidates_per_keyframe = 3;      // k: the most overlapping partners tried per keyframe; default 3
  double min_predicted_overlap = 0.3;   // fan footprint overlap (of the smaller footprint); default 0.3
  double min_time_separation_s = 30.0;  // nearer keyframes are left to the odometry; default 30 s
  // Pairs whose headings differ by more than this at the estimate are not registered, rad: an FLS sees
  // the near faces and the shadows of rocks, which swap over when seen from the other side (opposite
  // passes registered 1-2 m off on the simulated loop). In (0, pi]. Default 0.5 (29 deg).
  double max_heading_difference_rad = 0.5;
  // Features within this slant range beyond where a beam first meets the plane (the edge of the vertical
  // aperture, ImagingPing.beam_width_vertical_rad, or projection.max_abs_elevation_rad when the ping has
  // none) are dropped, m: that edge is a bright rise at the same place of every frame in the vehicle's
  // frame, and NDT aligns those arcs (a zero displacement) instead of the seabed. >= 0. Default 2.
  double near_edge_margin_m = 2.0;
  // The navigation's prediction between two keyframes: position sigma per metre travelled between them
  // plus a floor, m, and a heading sigma, rad (dead reckoning's drift, as for the camera). Defaults 0.05,
  // 0.5 m, 0.05 rad.
  double prior_sigma_per_m = 0.05;
  double prior_sigma_floor_m = 0.5;
  double prior_yaw_sigma_rad = 0.05;
  // A registration further from the prediction than this squared Mahalanobis distance (3 dof) is
  // rejected as "far_from_prior": NDT from a guess two metres off can lock onto a neighbouring rock.
  // > 0. Default 16.27 (chi-square 3 dof at 99.9 %).
  double prior_gate_chi2 = 16.27;
  // Added to the NDT covariance of every constraint: sigma of x and y, m, and of the heading, rad. NDT's
  // own covariance (a few cm, 0.003 rad) is the fit of the points to the cells; the flat-plane model
  // misplaces elevated returns (rock tops, relief), and on the simulated loop constraints registered from
  // the true poses were off by up to 0.9 m laterally and 0.05 rad, in a rotation about the fan's centre
  // (docs/slam/frontends.md). > 0. Defaults 0.5 m, 0.03 rad.
  double sigma_floor_m = 0.5;
  double sigma_floor_yaw_rad = 0.03;
  frontend::NdtOptions ndt = mission_ndt_defaults();
  detect::FeatureOptions features = mission_sonar_feature_defaults();
  frontend::PlaneProjectionOptions projection;

  // nullopt, or what is wrong: "sonar.candidates_per_keyframe = 0, must be >= 1".
  std::optional<std::string> check() const;
};

struct SonarReport {
  std::size_t frames = 0;                // keyframes with a sonar frame and a plane
  std::size_t frames_without_range = 0;  // keyframes with a sonar frame but no DVL range for the plane
  std::size_t points = 0;                // feature points placed on the plane, all keyframes
  // Feature points no elevation within the aperture puts on the plane (the ping's own aperture, then
  // projection.max_abs_elevation_rad).
  std::size_t off_plane = 0;
  std::size_t near_edge = 0;   // feature points dropped at the fan's near edge (near_edge_margin_m)
  std::size_t candidates = 0;  // pairs registered
  std::size_t accepted = 0;    // constraints added
  // By reason: the NDT rejections (frontend::to_string(NdtRejection)) and "far_from_prior".
  std::map<std::string, std::size_t> rejections;
  double seconds = 0.0;
};

// Adds PlanarFactor loop closures between the keyframes of `graph` (poses with stamps, at the current
// estimate) from the imaging-sonar frames in `auv_path`. Throws core::UsageError for bad options, and
// core::InputError naming the file for a ping that does not parse or whose samples do not match its
// beam and range counts, and for a sonar without a mounting record (its pose on the vehicle places every
// point). `tried` (optional): pairs already registered are skipped and the new ones added, so that rounds
// of add-then-solve try each pair once.
SonarReport add_sonar_constraints(const std::string& auv_path, posegraph::PoseGraph& graph,
                                  const SonarFrontendOptions& options, KeyPairs* tried = nullptr);

// Totals of several rounds.
SonarReport& operator+=(SonarReport& total, const SonarReport& round);

}  // namespace auvkit::tools
