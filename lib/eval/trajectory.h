// Trajectory accuracy: an estimated trajectory against the true one (auv-eval on /nav/pose, /slam/...,
// vs /truth/pose). Absolute trajectory error (ATE) after an optional alignment, and relative pose error
// (RPE) over a time or distance delta, as in
//   J. Sturm et al., "A benchmark for the evaluation of RGB-D SLAM systems", IROS 2012 (TUM RGB-D);
//   Z. Zhang, D. Scaramuzza, "A tutorial on quantitative trajectory evaluation for visual(-inertial)
//   odometry", IROS 2018 (rpg_trajectory_evaluation).
// Poses are T_world_body (geo::Pose3); times are nanoseconds since the epoch.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "eval/report.h"
#include "geo/pose.h"

namespace auvkit::eval {

struct StampedPose {
  uint64_t stamp_ns = 0;
  geo::Pose3 T_world_body;
};
// Any order: the functions below sort a copy by stamp.
using Trajectory = std::vector<StampedPose>;

// ---------------------------------------------------------------------------------------------------
// Association: which true pose each estimated pose is compared with.
//
// kInterpolate (default): for an estimate at t, the true poses at t0 <= t <= t1 bracketing it (t1 - t0 <=
//   max_interpolation_gap_ns) give
//     p(t) = (1 - s) p0 + s p1,  q(t) = slerp(q0, q1, s),  s = (t - t0) / (t1 - t0)
//   (SLERP along the shorter arc). Estimates outside the truth's span or across a gap are unmatched.
// kNearest: the true pose nearest in time, if |t - t_truth| <= max_time_difference_ns. Each true pose is
//   used once: when several estimates claim it, the nearest in time keeps it and the others are unmatched
//   (the one-to-one association of the TUM benchmark's associate.py).
enum class AssociationMethod { kInterpolate, kNearest };
std::string to_string(AssociationMethod method);                    // "interpolate", "nearest"
AssociationMethod parse_association_method(std::string_view text);  // throws core::UsageError

struct AssociationOptions {
  AssociationMethod method = AssociationMethod::kInterpolate;
  uint64_t max_time_difference_ns = 20'000'000;       // kNearest: 20 ms
  uint64_t max_interpolation_gap_ns = 1'000'000'000;  // kInterpolate: 1 s
  // Throws core::UsageError naming the field, its value and the rule.
  void validate() const;
};

struct PosePair {
  uint64_t stamp_ns = 0;  // the estimate's stamp
  geo::Pose3 estimate;    // T_world_body estimated
  geo::Pose3 truth;       // T_world_body true (interpolated or nearest)
};

struct Association {
  std::vector<PosePair> pairs;  // in time order
  std::size_t unmatched_estimates = 0;
};

Association associate(const Trajectory& estimate, const Trajectory& truth, const AssociationOptions& options);

// ---------------------------------------------------------------------------------------------------
// Alignment: the transform S that best maps estimated positions x_i onto true positions y_i,
//   S(x) = s R x + t,   minimizing  sum_i |y_i - (s R x_i + t)|^2
// over the degrees of freedom of the method:
//   kNone     S = identity: the estimate is in the truth's world frame (every auvkit product is, so this
//             is the default: it shows the error an operator would see).
//   kOrigin   S = T_truth_0 T_est_0^-1 from the first associated pair: the estimate starts exactly on the
//             truth (rotation and translation), like a dead-reckoning run initialised from truth.
//   kSE3      R, t (s = 1): Umeyama (1991) / Horn (1987) closed form: with centroids x_bar, y_bar and
//             Sigma = (1/n) sum (y_i - y_bar)(x_i - x_bar)^T = U D V^T,
//               R = U diag(1, 1, det(U V^T)) V^T,   t = y_bar - R x_bar
//   kSim3     as kSE3 with a scale: s = trace(D diag(1, 1, det(U V^T))) / sigma_x^2,
//             sigma_x^2 = (1/n) sum |x_i - x_bar|^2,   t = y_bar - s R x_bar  (monocular / scale drift)
//   kFourDof  yaw and translation only, R = Rz(theta): the right choice when roll and pitch are observable
//             (gravity from the IMU) and only position and heading drift, as on an AUV or a VIO system
//             (Zhang & Scaramuzza). With centred a_i = x_i - x_bar, b_i = y_i - y_bar, maximising
//             sum b_i^T Rz(theta) a_i gives
//               theta = atan2( sum (a_x b_y - a_y b_x),  sum (a_x b_x + a_y b_y) ),  t = y_bar - Rz x_bar
// Rotations follow: q_aligned = q_S q_est. Needs at least 1 pair (origin), 2 (4-DOF) or 3 (SE3, Sim3) pairs.
enum class Alignment { kNone, kOrigin, kSE3, kSim3, kFourDof };
std::string to_string(Alignment method);           // "none", "origin", "se3", "sim3", "4dof"
Alignment parse_alignment(std::string_view text);  // throws core::UsageError

struct AlignmentTransform {
  geo::Pose3 T_truth_estimate;  // R (as q) and t of S
  double scale = 1.0;           // s

  Eigen::Vector3d apply(const Eigen::Vector3d& x) const;
  geo::Pose3 apply(const geo::Pose3& T_world_body) const;
  nlohmann::ordered_json to_json() const;
};

// Uses the first max_pairs pairs (0 = all). Throws core::InputError when there are too few pairs.
AlignmentTransform align(std::span<const PosePair> pairs, Alignment method, std::size_t max_pairs = 0);

// ---------------------------------------------------------------------------------------------------
// Absolute trajectory error of the aligned estimate, per associated pair i:
//   translation  e_i = |p_truth_i - S(p_est_i)|                 (also its horizontal and vertical parts)
//   rotation     a_i = angle(R_truth_i^T R_S R_est_i)  in [0, pi]
// summarised by ErrorStats (RMSE is the ATE of Sturm et al.).
struct AteResult {
  Alignment alignment = Alignment::kNone;
  AlignmentTransform transform;
  ErrorStats translation_m;
  ErrorStats horizontal_m;  // |(north, east) error|
  ErrorStats vertical_m;    // |down error|
  ErrorStats rotation_rad;
  // Per pair, in association order (for plots; not in to_json()).
  std::vector<double> translation_error_m;
  std::vector<double> rotation_error_rad;

  void append_rows(std::vector<MetricRow>& rows) const;
  std::vector<MetricRow> rows() const { return rows_of(*this); }
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

AteResult absolute_trajectory_error(std::span<const PosePair> pairs, const AlignmentTransform& transform,
                                    Alignment alignment);

// ---------------------------------------------------------------------------------------------------
// Relative pose error over a delta (Sturm et al., eq. 1-2): for each pair i, j is the first later pair
// with t_j - t_i >= delta (kSeconds) or with a true path length s_j - s_i >= delta (kMetres, s = the
// cumulative length of the true positions); a pair whose interval exceeds 2 delta spans a gap in the
// data and is skipped. With P = truth, Q = aligned estimate,
//   E_ij = (P_i^-1 P_j)^-1 (Q_i^-1 Q_j)
//   translation error |trans(E_ij)|,   rotation error angle(E_ij)
// and, for kMetres, the drift 100 |trans(E_ij)| / (s_j - s_i) in percent of distance travelled. RPE is
// unaffected by a rigid alignment; a Sim(3) scale does carry through (the estimate's motion is scaled).
enum class RpeUnit { kSeconds, kMetres };
struct RpeOptions {
  double delta = 1.0;
  RpeUnit unit = RpeUnit::kSeconds;
  void validate() const;      // delta > 0 and finite
  std::string label() const;  // "1s", "10m"
};

struct RpeResult {
  RpeOptions options;
  ErrorStats translation_m;
  ErrorStats rotation_rad;
  ErrorStats drift_percent;  // kMetres only (count 0 otherwise)

  void append_rows(std::vector<MetricRow>& rows) const;
  std::vector<MetricRow> rows() const { return rows_of(*this); }
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

RpeResult relative_pose_error(std::span<const PosePair> pairs, const RpeOptions& options,
                              const AlignmentTransform& transform = {});

// ---------------------------------------------------------------------------------------------------
// Everything at once: associate, align, ATE, and RPE for each delta.
struct TrajectoryEvalOptions {
  AssociationOptions association;
  Alignment alignment = Alignment::kNone;
  std::size_t alignment_pairs = 0;  // align on the first N associated pairs only (0 = all)
  std::vector<RpeOptions> rpe = {RpeOptions{1.0, RpeUnit::kSeconds}};
  void validate() const;
};

struct TrajectoryResult {
  std::size_t estimate_poses = 0;
  std::size_t truth_poses = 0;
  std::size_t associated = 0;
  std::size_t unmatched_estimates = 0;
  AteResult ate;
  std::vector<RpeResult> rpe;

  std::vector<MetricRow> rows() const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

// Throws core::InputError when no pose associates or alignment has too few pairs.
TrajectoryResult evaluate_trajectory(const Trajectory& estimate, const Trajectory& truth,
                                     const TrajectoryEvalOptions& options = {});

// The angle of a rotation, in [0, pi]: 2 atan2(|v|, |w|) for q = (w, v), robust near 0 and pi.
double rotation_angle(const Eigen::Quaterniond& q);

}  // namespace auvkit::eval
