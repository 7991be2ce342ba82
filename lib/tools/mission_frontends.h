// Loop closures from what a mission's cameras and sonars saw (docs/slam/missions.md, "Front ends"): the
// keyframes of the navigation graph are paired by predicted overlap at the current estimate, the k most
// likely partners of each, and each pair is registered: two camera frames into a 5-DOF camera constraint
// (lib/vision), two imaging-sonar frames into a 3-DOF planar constraint (lib/frontend). Accepted constraints
// are added to the graph as loop closures; the caller solves again.
#pragma once

#include <cstddef>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <utility>

#include "posegraph/graph.h"
#include "vision/registration.h"

namespace auvkit::tools {

inline vision::RegistrationOptions mission_registration_defaults() {
  vision::RegistrationOptions o;
  o.bundle_adjustment.pixel_sigma_px = 0.25;
  return o;
}

struct CameraFrontendOptions {
  bool enabled = true;  // default true (a mission without a camera adds nothing)
  std::string topics =
      "^/camera/[^/]+/raw$";            // foxglove.RawImage topics (regex); default ^/camera/[^/]+/raw$
  double max_frame_offset_s = 0.5;      // a keyframe's image is the nearest within this; default 0.5 s
  int candidates_per_keyframe = 3;      // k: the most overlapping partners tried per keyframe; default 3
  double min_predicted_overlap = 0.3;   // fraction of the image predicted to overlap; default 0.3
  double min_time_separation_s = 30.0;  // nearer keyframes are left to the odometry; default 30 s
  // Distance along the optical axis to the scene used to predict overlap and bound the matching, metres;
  // 0: the DVL's range to its lock target (the hull or the seabed) at the keyframe, else 2 m. Default 0.
  double scene_depth_m = 0.0;
  // The navigation prior between two keyframes: position sigma per metre travelled between them, plus a
  // floor, and a rotation sigma (dead reckoning's drift, docs/slam/missions.md). Defaults 0.05, 0.1 m,
  // 0.05 rad.
  double prior_sigma_per_m = 0.05;
  double prior_sigma_floor_m = 0.1;
  double prior_rotation_sigma_rad = 0.05;
  // The registration; its bundle adjustment assumes 0.25 px keypoint noise here (the library's default
  // is 1 px): SIFT localises to a fraction of a pixel (0.07 px rms on the simulated hull), and at 1 px the
  // constraints came out about 7 times too wide in sigma (docs/slam/missions.md).
  vision::RegistrationOptions registration = mission_registration_defaults();

  std::optional<std::string> check() const;
};

struct FrontendReport {
  std::size_t camera_frames = 0;                         // keyframes with an image
  std::size_t camera_candidates = 0;                     // pairs registered
  std::size_t camera_accepted = 0;                       // constraints added
  std::map<std::string, std::size_t> camera_rejections;  // by RegistrationStatus, and
                                                         // "inconsistent_with_solution" (removed after)
  double camera_seconds = 0.0;
};

// Adds camera constraints between the keyframes of `graph` (poses with stamps, at the current estimate)
// from the images in `auv_path`. Throws core::InputError naming the file for an image or calibration that
// does not parse or disagrees with its calibration (size, encoding); a camera without a mounting record is
// an error too (its pose on the vehicle is the whole constraint).
// `tried` (optional) holds the keyframe pairs already registered, by key: they are skipped and the new ones
// added, so that rounds of add-then-solve (the estimate improves, other pairs come into view) try each
// pair once.
using KeyPairs = std::set<std::pair<posegraph::Key, posegraph::Key>>;
FrontendReport add_camera_constraints(const std::string& auv_path, posegraph::PoseGraph& graph,
                                      const CameraFrontendOptions& options, KeyPairs* tried = nullptr);

// Totals of several rounds.
FrontendReport& operator+=(FrontendReport& total, const FrontendReport& round);

// After a solve: the camera constraints that disagree with the solution, chi^2 of their 5-DOF residual at
// the current poses (with their own information) above max_chi2, are removed from the graph, and their
// count returned. Registration checks a constraint against the navigation's prior, which is loose; the
// solution, which every other constraint holds, is not: a wrong constraint whose matches happened to be
// consistent stands out there (one of 80 on the hull inspection, 9 sigma off in elevation). Solve again
// when any was removed. Default 20.5: the 99.9 % quantile of chi-square with 5 dof.
std::size_t remove_inconsistent_camera_constraints(posegraph::PoseGraph& graph, double max_chi2 = 20.5);

}  // namespace auvkit::tools
