// One EKF-SLAM local submap (docs/slam/submaps.md; Tardos, Neira, Newman & Leonard 2002). The state is
//   x = [t_x, t_y, t_z, yaw | L_1 | L_2 | ...]
// in the submap's base frame B: the gravity-aligned frame at the vehicle's position and heading when the
// submap started (x along that heading, z down). The vehicle starts at B's origin with zero covariance.
// Roll and pitch are not estimated: they come straight from the AHRS (they are observable from gravity
// and far better than anything landmarks could add); yaw is propagated by the AHRS heading increments
// with a random walk, so a slowly drifting heading shows up as uncertainty, not as a bias. Landmarks are
// 3-D points in B.
//
// Models, with R_rp = Ry(pitch) Rx(roll) and Rz(yaw) the rotation about B's z:
//   prediction   t += Rz(yaw) R_rp v_body dt,   yaw += delta_heading,   Q from the DVL sigma and the
//                heading random walk;
//   depth        z_depth - z_depth_at_start = t_z;
//   sighting     p_body = R_rp^T Rz(yaw)^T (L_j - t), noise = the sighting's covariance;
// associated by JCBB (jcbb.h) against the submap's landmarks; an unpaired sighting starts a tentative
// landmark, dropped unless it is seen min_observations times within tentative_timeout_s.
//
// Smoothing (options.smooth): the forward pass logs what a Rauch-Tung-Striebel backward pass over the
// augmented state needs (docs/slam/submaps.md#smoothing); smoothed_history() runs it from the current
// state, so that a landmark re-observed late in the submap also corrects the poses before it.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "posegraph/sighting.h"
#include "submap/jcbb.h"

namespace auvkit::submap {

struct EkfSubmapOptions {
  // DVL velocity noise for samples that state none, m/s per axis (white, per sample); default 0.02.
  double dvl_sigma_mps = 0.02;
  // Random walk of the heading between AHRS increments, rad/sqrt(s); default 1e-3 (covers a heading
  // drift of about 0.06 deg/s over a minute).
  double heading_random_walk_rad_per_sqrt_s = 1e-3;
  // Depth sensor noise for samples that state none, metres; default 0.05.
  double depth_sigma_m = 0.05;
  // Apply a depth update at every DVL step; default true.
  bool use_depth = true;
  // A submap ends as soon as it holds this many confirmed landmarks (tentative ones do not count, so
  // clutter does not cut submaps short; a ping that confirms several can take it a few past); default 20.
  std::size_t max_landmarks = 20;
  // ... or when the vehicle's horizontal position sigma in it (square root of the larger eigenvalue of
  // the x-y covariance) exceeds this, metres; default 2.
  double max_position_sigma_m = 2.0;
  // A landmark is kept (confirmed) once seen this many times; default 2 (one-off clutter is dropped).
  std::size_t min_observations = 2;
  // A tentative landmark not confirmed within this long after its first sighting is dropped, seconds;
  // default infinity: kept until the submap ends (drop_tentative() then removes the unconfirmed ones).
  // Side-scan objects are often re-seen only on the next line, minutes later; a finite timeout drops
  // them as clutter (docs/slam/submaps.md#tentative-landmarks). A finite value bounds the state's growth
  // under heavy clutter.
  double tentative_timeout_s = std::numeric_limits<double>::infinity();
  // Association of sightings with the submap's landmarks; defaults as in JcbbOptions.
  JcbbOptions association;
  // false: plain individual-compatibility nearest neighbour instead of JCBB (for comparison; a sighting
  // whose nearest landmark another sighting of the ping took starts a new landmark); default true.
  bool use_jcbb = true;
  // Log the forward pass for the Rauch-Tung-Striebel smoother (smoothed_history()); default true. Costs
  // about 5 n + 40 doubles a prediction (n: the state's size then) and an n x n LDLT factorisation per
  // prediction; false: nothing is logged and smoothed_history() throws.
  bool smooth = true;

  std::optional<std::string> check() const;
};

struct SubmapLandmark {
  std::size_t observations = 0;
  std::uint64_t first_stamp_ns = 0;
  std::uint64_t last_stamp_ns = 0;
};

// A filtered vehicle pose in the base frame, at one stamp.
struct SubmapPose {
  std::uint64_t stamp_ns = 0;
  Eigen::Vector4d x_base = Eigen::Vector4d::Zero();  // t_x, t_y, t_z (m), yaw (rad) in B
  Eigen::Matrix4d covariance = Eigen::Matrix4d::Zero();
  double roll_rad = 0.0;  // from the AHRS
  double pitch_rad = 0.0;
};

struct ObserveStats {
  std::size_t associated = 0;  // sightings paired with a landmark of the submap
  std::size_t added = 0;       // sightings that started a new (tentative) landmark
};

class EkfSubmap {
 public:
  // The submap's base is the vehicle pose at start_stamp_ns; start_depth_m is the depth there (the depth
  // updates are differences from it).
  EkfSubmap(std::uint64_t start_stamp_ns, double start_depth_m, const EkfSubmapOptions& options);

  // Dead reckoning from the state's stamp to stamp_ns (>= stamp()) with a body velocity, the roll and
  // pitch at stamp_ns and the heading change over the interval.
  void predict(std::uint64_t stamp_ns, const Eigen::Vector3d& v_body_mps, double sigma_mps, double roll_rad,
               double pitch_rad, double delta_heading_rad);
  // A depth reading (world z of the body origin) at the state's stamp.
  void update_depth(double depth_m, double sigma_m);
  // Sightings of one ping at the state's stamp: JCBB against the landmarks, a joint update with the
  // pairings, new tentative landmarks for the rest; then drops tentative landmarks past their timeout.
  ObserveStats observe(const std::vector<posegraph::LandmarkSighting>& batch, double roll_rad,
                       double pitch_rad);
  // Appends the current vehicle pose to the history.
  void record_pose(double roll_rad, double pitch_rad);
  // Drops every landmark with fewer than min_observations sightings (at the submap's end); returns how
  // many.
  std::size_t drop_tentative();
  // The recorded poses (history()'s stamps, in order) smoothed over every measurement of the submap so
  // far: a Rauch-Tung-Striebel backward pass over the logged predictions, from the current state. The
  // last pose equals the filtered one when it was recorded after the last update. Throws
  // core::UsageError when options.smooth was false.
  std::vector<SubmapPose> smoothed_history() const;
  // The same backward pass from a better estimate of the final state than the filter's own: x_final,
  // P_final over the current state's layout (vehicle, then the landmarks in order), e.g. the global
  // map's estimate after loop closures, expressed in this submap's base. Throws core::UsageError when
  // options.smooth was false or the sizes differ from the state's.
  std::vector<SubmapPose> smoothed_history(const Eigen::VectorXd& x_final,
                                           const Eigen::MatrixXd& P_final) const;

  std::uint64_t stamp() const { return stamp_ns_; }
  std::uint64_t start_stamp() const { return start_stamp_ns_; }
  double start_depth_m() const { return start_depth_m_; }
  std::size_t landmark_count() const { return landmarks_.size(); }
  // Landmarks seen at least min_observations times.
  std::size_t confirmed_count() const;
  double position_sigma_m() const;
  const Eigen::VectorXd& state() const { return x_; }
  const Eigen::MatrixXd& covariance() const { return P_; }
  const std::vector<SubmapLandmark>& landmarks() const { return landmarks_; }
  const std::vector<SubmapPose>& history() const { return history_; }

 private:
  void remove_landmark(std::size_t j);
  void add_landmark(const posegraph::LandmarkSighting& s, const Eigen::Matrix3d& R_rp);
  void drop_timed_out();

  // One event of the forward pass, as the backward pass needs it (docs/slam/submaps.md#smoothing).
  struct LogEntry {
    enum class Kind { kPredict, kAddLandmark, kRemoveLandmark, kPose } kind = Kind::kPose;
    // kPredict: the full filtered state before the prediction (x_k|k), the predicted vehicle
    // (x^v_k+1|k), the filtered vehicle covariance P^vv_k|k, the vehicle rows of the smoother gain
    // C_v = P^v_k|k F^T P_k+1|k^-1 (4 x n) and C_v P_k+1|k C_v^T.
    // kRemoveLandmark: the landmark's offset in the state; x_k (its mean), x_rest (the rest of the
    // state), gain B = P_jR P_R^-1 (3 x n-3), conditional covariance P_jj - B P_Rj in cov_vv's top left.
    Eigen::VectorXd x;
    Eigen::Vector4d x_predicted_v = Eigen::Vector4d::Zero();
    Eigen::Matrix4d cov_vv = Eigen::Matrix4d::Zero();
    Eigen::MatrixXd gain;
    Eigen::Matrix4d gain_cov = Eigen::Matrix4d::Zero();
    Eigen::VectorXd x_rest;
    Eigen::Index offset = 0;
    std::size_t pose = 0;  // kPose: index into history_
  };

  EkfSubmapOptions options_;
  std::uint64_t start_stamp_ns_;
  std::uint64_t stamp_ns_;
  double start_depth_m_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  std::vector<SubmapLandmark> landmarks_;
  std::vector<SubmapPose> history_;
  std::vector<LogEntry> log_;  // empty unless options_.smooth
};

// Rz(yaw) about the z axis (down), the yaw of ZYX attitude.
Eigen::Matrix3d rot_z(double yaw_rad);
// d Rz / d yaw.
Eigen::Matrix3d rot_z_derivative(double yaw_rad);
// Ry(pitch) Rx(roll).
Eigen::Matrix3d rot_roll_pitch(double roll_rad, double pitch_rad);

}  // namespace auvkit::submap
