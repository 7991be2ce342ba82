// From .auv messages to the plain structs the metrics take (module eval_proto: the metrics themselves do
// not depend on protobuf). Read liberally: unset fields take their documented meaning, an unset
// quaternion (all zero, as proto3 leaves it) is the identity; what cannot be used throws core::InputError
// naming the message and the problem (the caller adds the file and record).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "auvkit/detection.pb.h"
#include "auvkit/mesh.pb.h"
#include "auvkit/nav.pb.h"
#include "auvkit/plan.pb.h"
#include "auvkit/track.pb.h"
#include "auvkit/truth.pb.h"
#include "eval/coverage.h"
#include "eval/grid.h"
#include "eval/mesh.h"
#include "eval/points.h"
#include "eval/trajectory.h"
#include "foxglove/Grid.pb.h"

namespace auvkit::eval {

Eigen::Vector3d vector_from(const foxglove::Vector3& v);
// Normalized; all-zero = identity.
Eigen::Quaterniond quaternion_from(const foxglove::Quaternion& q);

// T_world_body of a NavState (/nav/pose, /truth/pose) or a PoseWithCovariance.
StampedPose stamped_pose_from(const ::auvkit::NavState& msg);
StampedPose stamped_pose_from(const ::auvkit::PoseWithCovariance& msg);
// Every pose of a Trajectory message (/slam/trajectory, /truth/trajectory).
Trajectory trajectory_from(const ::auvkit::Trajectory& msg);

// Detections with a world position (position_m set); the others cannot be matched in the world and are
// left out. id, class, score carried over.
std::vector<ObjectPoint> objects_from(const ::auvkit::Detections& msg);
std::vector<ObjectPoint> objects_from(const ::auvkit::TruthObjects& msg);
// Tracks, confirmed ones only unless all_statuses (deleted tracks are always left out).
std::vector<ObjectPoint> objects_from(const ::auvkit::Tracks& msg, bool all_statuses = false);

// The inline arrays of a Mesh. Throws core::InputError when they are not whole triplets, an index is out
// of range, or the mesh lives only in an attachment (load the PLY/OBJ/STL attachment instead).
TriangleMesh mesh_from(const ::auvkit::Mesh& msg);

// Coverage viewpoints: every waypoint of a CoveragePlan (position, yaw, pitch; roll 0), in tour order, or
// the vehicle's pose of a NavState (yaw, pitch, roll from its orientation).
std::vector<Viewpoint> viewpoints_from(const ::auvkit::CoveragePlan& msg);
Viewpoint viewpoint_from(const ::auvkit::NavState& msg);

// Which packed fields of a foxglove.Grid hold depth and its sigma (docs/format.md: map layers depth_m,
// uncertainty_m; the channel metadata auvkit.grid.layer.<field>.nodata gives the empty value).
struct GridFields {
  std::string depth = "depth_m";
  std::string sigma = "uncertainty_m";  // "" or absent from the grid: no sigma
  std::optional<double> nodata;         // cells equal to it (or NaN) have no data
};

// Throws core::InputError for a missing depth field, a field type that is not numeric, strides that do
// not fit the data, or a grid that is not horizontal (roll or pitch in its pose).
DepthGrid depth_grid_from(const foxglove::Grid& msg, const GridFields& fields = {});

}  // namespace auvkit::eval
