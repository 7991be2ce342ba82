// The pose graph: the variables and factors slam-batch optimises (lib/slam), and what the graph files
// (g2o, TORO, iSAM; posegraph/graph_io.h) hold. Plain C++ and Eigen, no Ceres, so the onboard runner can
// build and keep a graph and the desktop tools can read, write, check and initialise one.
//
// Conventions (docs/slam/posegraph.md):
// - A pose vertex is T_world_body (geo::Pose3). A 2-D (planar) graph stores its poses as planar Pose3
//   values: z = 0 and a rotation about z by theta (planar_pose(), yaw_of()).
// - A relative-pose edge measures T_from_to = T_world_from^-1 T_world_to (the pose of `to` seen from
//   `from`), as g2o's EDGE_SE2 / EDGE_SE3:QUAT do.
// - Information matrices are in the tangent order of the residual the solver forms:
//     2-D (3x3): (x, y, theta)
//     3-D (6x6): (x, y, z, rx, ry, rz), translation R_from^T (t_to - t_from) - t_meas and rotation
//                2 vec(q_meas^-1 q_from^-1 q_to), which is the rotation vector to first order.
//   This is the order and convention of g2o files as SE-Sync, GTSAM and Ceres's examples read them.
// - Keys are the files' vertex ids; poses and landmarks share one id space, as in g2o.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "geo/pose.h"

namespace auvkit::posegraph {

using Key = std::int64_t;

enum class Dimension { k2, k3 };
inline int tangent_dim(Dimension d) { return d == Dimension::k2 ? 3 : 6; }

// Planar poses as Pose3: rotation about z by theta, z = 0.
inline geo::Pose3 planar_pose(double x, double y, double theta) {
  geo::Pose3 T;
  T.q = Eigen::Quaterniond(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
  T.p_m = Eigen::Vector3d(x, y, 0.0);
  return T;
}
// The rotation angle about z of a (planar) rotation, in (-pi, pi].
inline double yaw_of(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.toRotationMatrix();
  return std::atan2(R(1, 0), R(0, 0));
}

// Which kind of relative measurement an edge is: robust losses and outlier rejection apply per kind.
enum class EdgeKind {
  kOdometry,     // dead reckoning between consecutive keyframes (trusted by outlier rejection)
  kLoopClosure,  // any other relative pose (place recognition, registration, file loop closures)
};

struct PoseVertex {
  Key id = 0;
  geo::Pose3 T_world_body;
  bool fixed = false;                     // held constant by the solver (g2o FIX)
  std::optional<std::uint64_t> stamp_ns;  // the keyframe's time when it came from a mission
};

struct LandmarkVertex {
  Key id = 0;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();  // 2-D graphs: z = 0
};

// Where a factor came from, so that a warning or error can name it: "torus3D.g2o:5012" or "sonar 17->230".
struct SourceRef {
  std::string file;
  std::size_t line = 0;  // 1-based; 0 when it did not come from a file
};

// Relative pose between two pose vertices (odometry, loop closures).
struct RelativePoseEdge {
  Key from = 0;
  Key to = 0;
  geo::Pose3 T_from_to;
  Eigen::MatrixXd information;  // 3x3 (2-D) or 6x6 (3-D), tangent order above
  EdgeKind kind = EdgeKind::kLoopClosure;
  SourceRef source;
};

// A prior on one pose: information 3x3 (2-D) or 6x6 (3-D) in the same tangent order, the error being
// that of the relative edge from the prior to the pose.
struct PosePrior {
  Key id = 0;
  geo::Pose3 T_world_body;
  Eigen::MatrixXd information;
  SourceRef source;
};

// Absolute depth of the body origin (world z, down positive), from the pressure sensor.
struct DepthFactor {
  Key id = 0;
  double depth_m = 0.0;
  double sigma_m = 0.1;
  SourceRef source;
};

// Absolute roll and pitch (gravity is observable by the IMU; yaw is not), ZYX Euler angles of
// T_world_body's rotation.
struct RollPitchFactor {
  Key id = 0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  Eigen::Matrix2d information = Eigen::Matrix2d::Identity();
  SourceRef source;
};

// Absolute position of the body origin in the world frame (GNSS at the surface, USBL, LBL). With
// horizontal_only the z row is ignored (a GNSS fix says nothing useful about depth below the antenna).
struct PositionFactor {
  Key id = 0;
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  bool horizontal_only = false;
  SourceRef source;
};

// 3-DOF planar constraint from sonar registration (HAUV): the x, y and yaw of `to` relative to `from` in
// the local plane of the hull or seabed, here the plane z = const of `from`'s body frame rotated to level.
// Residual (dx, dy, dyaw) with information in that order.
struct PlanarFactor {
  Key from = 0;
  Key to = 0;
  double dx_m = 0.0;
  double dy_m = 0.0;
  double dyaw_rad = 0.0;
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  EdgeKind kind = EdgeKind::kLoopClosure;
  SourceRef source;
};

// 5-DOF camera constraint (HAUV): two-view registration gives the relative rotation and the direction
// of the baseline, not its length. Azimuth and elevation of the unit baseline t_from_to / |t_from_to| in
// `from`'s body frame (azimuth = atan2(y, x), elevation = atan2(-z, hypot(x, y)), up positive), then the
// rotation error (rotation vector of q_meas^-1 q_from_to). Information 5x5 in (azimuth, elevation, rx, ry,
// rz).
struct CameraFactor {
  Key from = 0;
  Key to = 0;
  double azimuth_rad = 0.0;
  double elevation_rad = 0.0;
  Eigen::Quaterniond q_from_to = Eigen::Quaterniond::Identity();
  Eigen::Matrix<double, 5, 5> information = Eigen::Matrix<double, 5, 5>::Identity();
  EdgeKind kind = EdgeKind::kLoopClosure;
  SourceRef source;
};

// A landmark seen from a pose: its position in the body frame (a detection's range and bearing, a track).
// 2-D graphs use x and y only (information's top-left 2x2).
struct LandmarkObservation {
  Key pose = 0;
  Key landmark = 0;
  Eigen::Vector3d p_body_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  SourceRef source;
};

class PoseGraph {
 public:
  explicit PoseGraph(Dimension dimension = Dimension::k3) : dimension_(dimension) {}

  Dimension dimension() const { return dimension_; }
  void set_dimension(Dimension d) { dimension_ = d; }
  bool planar() const { return dimension_ == Dimension::k2; }

  // Vertices. Adding an existing key replaces its value (a file that states a vertex twice).
  PoseVertex& add_pose(const PoseVertex& vertex);
  LandmarkVertex& add_landmark(const LandmarkVertex& vertex);
  // nullptr when absent.
  const PoseVertex* find_pose(Key id) const;
  PoseVertex* find_pose(Key id);
  const LandmarkVertex* find_landmark(Key id) const;
  LandmarkVertex* find_landmark(Key id);
  // The slot of a key in poses() / landmarks(); nullopt when absent.
  std::optional<std::size_t> pose_slot(Key id) const;
  std::optional<std::size_t> landmark_slot(Key id) const;

  const std::vector<PoseVertex>& poses() const { return poses_; }
  // Values may be changed in place; add vertices only through add_pose() (it keeps the key index).
  std::vector<PoseVertex>& poses() { return poses_; }
  const std::vector<LandmarkVertex>& landmarks() const { return landmarks_; }
  std::vector<LandmarkVertex>& landmarks() { return landmarks_; }

  // Factors: appended freely; the solver checks that every key they name exists.
  std::vector<RelativePoseEdge> edges;
  std::vector<PosePrior> priors;
  std::vector<DepthFactor> depths;
  std::vector<RollPitchFactor> roll_pitch;
  std::vector<PositionFactor> positions;
  std::vector<PlanarFactor> planar_constraints;
  std::vector<CameraFactor> camera_constraints;
  std::vector<LandmarkObservation> observations;

  std::size_t factor_count() const {
    return edges.size() + priors.size() + depths.size() + roll_pitch.size() + positions.size() +
           planar_constraints.size() + camera_constraints.size() + observations.size();
  }

 private:
  Dimension dimension_;
  std::vector<PoseVertex> poses_;
  std::vector<LandmarkVertex> landmarks_;
  std::unordered_map<Key, std::size_t> pose_slots_;
  std::unordered_map<Key, std::size_t> landmark_slots_;
};

}  // namespace auvkit::posegraph
