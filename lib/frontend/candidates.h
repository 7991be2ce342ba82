// Link proposals from predicted footprint overlap (HAUV; docs/slam/frontends.md): which pairs of
// keyframes saw the same patch of hull or seabed, judged from the current estimate, so that only those go
// to registration. Each keyframe's footprint is a convex polygon on the local plane in its own level frame
// (a sonar fan, a camera's frustum on the plane). The overlap of two is the area of their intersection
// (convex clipping) over the smaller footprint's area. The estimate is uncertain: the relative pose is
// taken as Gaussian with covariance Sigma_i + Sigma_j (the two marginals, cross-correlation ignored, which
// over-states it: conservative for proposals) and evaluated at the 7 points of an unscented transform
// (mean and +-sqrt(3.5) sigma along each principal axis of (x, y, yaw), equal weights 1/7), giving
//     probability = fraction of those with overlap >= min_overlap,   expected overlap = their mean.
// Pairs closer than min_index_gap in keyframe order are neighbours in time (odometry links them); for
// each keyframe j the k pairs (i, j), i < j, with the highest probability (then expected overlap) are kept.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "frontend/ndt.h"
#include "posegraph/graph.h"

namespace auvkit::frontend {

// A convex polygon, vertices in order. "Counter-clockwise" below means positive signed area in (x, y)
// (drawn with x forward and y starboard seen from above, that turns clockwise on the page); propose_links
// accepts either order and reverses clockwise footprints itself.
using Polygon = std::vector<Eigen::Vector2d>;

// Signed area (positive for counter-clockwise vertices), m^2.
double signed_area(const Polygon& polygon);
// The intersection of two convex polygons (Sutherland-Hodgman; both counter-clockwise). Empty when
// they do not overlap.
Polygon clip_convex(const Polygon& subject, const Polygon& clip);
// The polygon in the world: every vertex through the planar pose T_world_frame.
Polygon transform(const Polygon& polygon, const Planar& T_world_frame);

// A sonar fan in the level frame: apex at (apex_x_m, apex_y_m), looking along heading_rad (0 =
// forward), between min_range_m and max_range_m, field of view fov_rad. The far arc is arc_segments
// chords (inscribed: 8 chords over 90 deg lose 1 % of the area); the near arc is replaced by its chord,
// which makes the polygon the fan's convex hull (the annular sector itself is not convex). Counter-
// clockwise. Throws core::UsageError for a negative or inverted range, a field of view outside (0, pi)
// or fewer than 1 segment.
Polygon sonar_fan_footprint(double min_range_m, double max_range_m, double fov_rad, int arc_segments = 8,
                            double apex_x_m = 0, double apex_y_m = 0, double heading_rad = 0);

// A pinhole camera's footprint on the plane z = plane_z_m of the level frame (z down: the seabed at
// altitude is + altitude): the image corners' rays through T_level_camera (camera optical frame: x
// right, y down, z along the axis) intersected with the plane. Throws core::UsageError when a corner
// ray does not reach the plane ahead of the camera (the frustum is not bounded there).
Polygon camera_footprint(const geo::Pose3& T_level_camera, double fx_px, double fy_px, double cx_px,
                         double cy_px, int width_px, int height_px, double plane_z_m);

struct CandidateOptions {
  // Overlap that counts as "seeing the same patch": intersection area / smaller area, in (0, 1].
  // Default 0.3 (NDT needs a good share of common points; docs/slam/frontends.md).
  double min_overlap = 0.3;
  // Pairs kept with at least this probability of overlap >= min_overlap (and never one with
  // probability 0), in [0, 1]. Default 0.4 (3 of the 7 sigma points).
  double min_probability = 0.4;
  // Keyframes fewer than this apart in order are neighbours in time, not proposed, >= 1. Default 5.
  int min_index_gap = 5;
  // Pairs kept per keyframe (against earlier ones), >= 1. Default 3.
  int k = 3;

  // nullopt, or what is wrong: "candidates.k = 0, must be >= 1".
  std::optional<std::string> check() const;
};

struct FootprintKeyframe {
  posegraph::Key id = 0;
  Planar T_world_frame;                                  // current estimate (level frame in the world)
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // marginal of (x, y, yaw), m^2, rad^2
  Polygon footprint;                                     // in the keyframe's level frame, convex, CCW
};

struct Candidate {
  posegraph::Key from = 0;      // earlier keyframe
  posegraph::Key to = 0;        // later keyframe
  double overlap = 0;           // at the current estimate
  double expected_overlap = 0;  // mean over the sigma points
  double probability = 0;       // fraction of sigma points with overlap >= min_overlap
  Planar T_from_to;             // predicted relative pose: the prior for registration
};

// Overlap of two convex counter-clockwise footprints placed in the world (intersection area / smaller area,
// in [0, 1]).
double footprint_overlap(const Polygon& a_world, const Polygon& b_world);

// The proposals, sorted by `to` then by decreasing probability. Throws core::UsageError for bad options,
// a footprint with fewer than 3 vertices, zero area or not convex, or a covariance that is not symmetric
// positive semi-definite, naming the keyframe.
std::vector<Candidate> propose_links(std::span<const FootprintKeyframe> keyframes,
                                     const CandidateOptions& options);

}  // namespace auvkit::frontend
