// Imaging-sonar (FLS) feature points placed on the local plane (docs/slam/frontends.md, docs/frames.md).
//
// An imaging sonar measures range and bearing, not elevation: a return at range r and bearing b lies
// somewhere on the arc
//     p_sonar(phi) = r (cos phi cos b, cos phi sin b, sin phi)      (sonar frame, FSD: x boresight,
//                                                                  y starboard, z down; phi down positive)
// for phi within the vertical aperture. HAUV (Johannsson et al., IROS 2010) fixes phi by assuming the
// points lie on a plane: the seabed `altitude_m` below the vehicle, or the hull `standoff_m` above it. The
// plane is horizontal in the vehicle's *level* frame L: body rotated by roll and pitch only (origin at the
// body origin, x forward and y starboard projected on the horizontal, z down), so
//     p_L = R_level_body (R_body_sonar p_sonar(phi) + p_body_sonar),   R_level_body = Ry(pitch) Rx(roll),
// and phi solves p_L.z = plane_z (altitude_m > 0 below, -standoff_m above). Writing
// p_L.z = A cos phi + B sin phi + c gives phi = atan2(B, A) +- acos((plane_z - c) / hypot(A, B)); the
// root inside the aperture nearest the sonar's axis is kept. The output is (p_L.x, p_L.y): the point on
// the plane seen from above, in the frame whose relative poses are PlanarFactor's (x, y, yaw).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "detect/fls_detector.h"
#include "detect/sonar_features.h"
#include "geo/mounting.h"

namespace auvkit::frontend {

struct PlaneProjectionOptions {
  // Largest |elevation| from the sonar's x-y plane a return can come from: half the vertical aperture,
  // rad. In (0, pi/2). Default 0.35 (20 deg: vertical beams of FLS are 14-20 deg wide; a little margin
  // for the altitude's error).
  double max_abs_elevation_rad = 0.35;

  // nullopt, or what is wrong: "sonar_points.max_abs_elevation_rad = 2, must be in (0, pi/2)".
  std::optional<std::string> check() const;
};

// Which plane the features lie on, in the level frame (z down).
struct LocalPlane {
  double plane_z_m = 0;  // + below the body origin (seabed at altitude), - above (hull at standoff)
  static LocalPlane seabed(double altitude_m) { return {altitude_m}; }
  static LocalPlane hull(double standoff_m) { return {-standoff_m}; }
};

struct PlaneProjectionStats {
  int projected = 0;
  int off_plane = 0;  // no elevation within the aperture reaches the plane at that range and bearing
};

// One return: range (m) and bearing (rad, + to starboard) in the sonar frame, onto the plane. nullopt
// when no elevation within the aperture reaches it. Throws core::UsageError for bad options, a
// non-finite or non-positive range, or a plane through the sonar.
std::optional<Eigen::Vector2d> project_to_plane(double range_m, double bearing_rad, double roll_rad,
                                                double pitch_rad, const geo::SensorMounting& sonar,
                                                const LocalPlane& plane,
                                                const PlaneProjectionOptions& options);

// Every feature of a polar image (row = range, column = beam; detect::PolarGeometry) onto the plane.
// Clears and fills `out`; returns how many were projected and how many were off the plane (counted,
// not silently lost: a large off_plane count means a wrong altitude or mounting).
PlaneProjectionStats features_to_plane(std::span<const detect::FeaturePoint> features,
                                       const detect::PolarGeometry& geometry, double roll_rad,
                                       double pitch_rad, const geo::SensorMounting& sonar,
                                       const LocalPlane& plane, const PlaneProjectionOptions& options,
                                       std::vector<Eigen::Vector2d>& out);

}  // namespace auvkit::frontend
