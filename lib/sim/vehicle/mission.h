// Mission plans from the scenario's "mission" object, as a list of waypoints (docs/sim/vehicle.md):
//   "lawnmower"   parallel survey lines (boustrophedon) at a depth or an altitude, line-of-sight guidance
//   "waypoints"   a list of [n, e, d] or objects with speed / heading
//   "hull_strips" horizontal strips at several depths along a structure's side(s) at a standoff, facing it
//   "box"         a closed rectangle of legs around a point (a stern identification box) at several depths
//
// A leg runs from waypoint i - 1 to waypoint i at waypoint i's speed. A waypoint with hold_yaw is reached
// in station-keeping (hover) mode: the vehicle tracks the straight leg in position with its heading held at
// yaw_rad (crabbing sideways with the sway thruster); otherwise the leg is followed by integral
// line-of-sight guidance with the heading along the path (yaw_rad then is the leg's direction).
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "sim/config.h"
#include "sim/world.h"

namespace auvkit::sim {

// Kinds of a CoveragePlan waypoint: the leg ending at a line_end (or a hull_relative after a line_start)
// is a survey line; the leg ending at a line_start or transit is a transit.
enum class WaypointKind { kTransit, kLineStart, kLineEnd, kHullRelative };
std::string to_string(WaypointKind kind);  // "transit", "line_start", "line_end", "hull_relative"

struct PlanWaypoint {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // world NED; z is the planned depth
  double yaw_rad = 0.0;    // held heading (hold_yaw) or the direction of the leg ending here
  bool hold_yaw = false;   // hover mode: heading held at yaw_rad, position tracked with sway
  double speed_mps = 1.0;  // on the leg ending here
  // When finite, the depth follows the seabed: z = seabed depth under the vehicle - altitude_m
  // (position_m.z() then holds the depth planned from the seabed at this waypoint).
  double altitude_m = std::numeric_limits<double>::quiet_NaN();
  WaypointKind kind = WaypointKind::kTransit;

  bool altitude_mode() const { return altitude_m == altitude_m; }
};

struct MissionPlan {
  std::string type;  // "lawnmower", "waypoints", "hull_strips", "box"
  std::vector<PlanWaypoint> waypoints;
};

// Builds the plan from the "mission" object and calls mission.finish(). Throws core::InputError naming the
// key (an unknown structure name lists the world's structures). At least two waypoints result.
MissionPlan build_mission_plan(Config& mission, const World& world);

// Length of the path through the waypoints (3-D straight legs) and its duration at the legs' speeds.
double plan_length_m(const std::vector<PlanWaypoint>& plan);
double plan_duration_s(const std::vector<PlanWaypoint>& plan);

}  // namespace auvkit::sim
