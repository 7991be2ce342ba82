#include "eval/trajectory.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/error.h"

namespace auvkit::eval {

namespace {

constexpr double kNsPerS = 1e9;

Trajectory sorted_copy(const Trajectory& t) {
  Trajectory s = t;
  std::stable_sort(s.begin(), s.end(),
                   [](const StampedPose& a, const StampedPose& b) { return a.stamp_ns < b.stamp_ns; });
  return s;
}

uint64_t abs_diff(uint64_t a, uint64_t b) { return a > b ? a - b : b - a; }

std::string unit_name(RpeUnit u) { return u == RpeUnit::kSeconds ? "s" : "m"; }

}  // namespace

double rotation_angle(const Eigen::Quaterniond& q) {
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

// ----- names ------------------------------------------------------------------------------------------

std::string to_string(AssociationMethod method) {
  return method == AssociationMethod::kInterpolate ? "interpolate" : "nearest";
}

AssociationMethod parse_association_method(std::string_view text) {
  if (text == "interpolate") return AssociationMethod::kInterpolate;
  if (text == "nearest") return AssociationMethod::kNearest;
  throw core::UsageError("eval.trajectory.association = '" + std::string(text) +
                         "', must be interpolate or nearest");
}

std::string to_string(Alignment method) {
  switch (method) {
    case Alignment::kNone:
      return "none";
    case Alignment::kOrigin:
      return "origin";
    case Alignment::kSE3:
      return "se3";
    case Alignment::kSim3:
      return "sim3";
    case Alignment::kFourDof:
      return "4dof";
  }
  return "none";
}

Alignment parse_alignment(std::string_view text) {
  for (Alignment a :
       {Alignment::kNone, Alignment::kOrigin, Alignment::kSE3, Alignment::kSim3, Alignment::kFourDof}) {
    if (text == to_string(a)) return a;
  }
  throw core::UsageError("eval.trajectory.alignment = '" + std::string(text) +
                         "', must be none, origin, se3, sim3 or 4dof");
}

void AssociationOptions::validate() const {
  // max_time_difference_ns = 0 is legal: exact stamps only.
  if (method == AssociationMethod::kInterpolate && max_interpolation_gap_ns == 0) {
    throw core::UsageError("eval.trajectory.max_interpolation_gap_ns = 0, must be > 0");
  }
}

void RpeOptions::validate() const {
  if (!(delta > 0.0) || !std::isfinite(delta)) {
    throw core::UsageError("eval.trajectory.rpe.delta = " + format_value(delta) + ", must be > 0");
  }
}

std::string RpeOptions::label() const { return format_value(delta) + unit_name(unit); }

void TrajectoryEvalOptions::validate() const {
  association.validate();
  for (const RpeOptions& r : rpe) r.validate();
}

// ----- association ------------------------------------------------------------------------------------

Association associate(const Trajectory& estimate_in, const Trajectory& truth_in,
                      const AssociationOptions& options) {
  options.validate();
  const Trajectory estimate = sorted_copy(estimate_in);
  const Trajectory truth = sorted_copy(truth_in);
  Association out;
  auto stamp_less = [](const StampedPose& p, uint64_t t) { return p.stamp_ns < t; };

  if (options.method == AssociationMethod::kInterpolate) {
    for (const StampedPose& e : estimate) {
      auto it = std::lower_bound(truth.begin(), truth.end(), e.stamp_ns, stamp_less);
      if (it != truth.end() && it->stamp_ns == e.stamp_ns) {
        out.pairs.push_back({e.stamp_ns, e.T_world_body, it->T_world_body});
        continue;
      }
      if (it == truth.begin() || it == truth.end()) {
        ++out.unmatched_estimates;  // outside the truth's time span
        continue;
      }
      const StampedPose& b = *it;
      const StampedPose& a = *(it - 1);
      if (b.stamp_ns - a.stamp_ns > options.max_interpolation_gap_ns) {
        ++out.unmatched_estimates;
        continue;
      }
      const double s =
          static_cast<double>(e.stamp_ns - a.stamp_ns) / static_cast<double>(b.stamp_ns - a.stamp_ns);
      geo::Pose3 T;
      T.p_m = (1.0 - s) * a.T_world_body.p_m + s * b.T_world_body.p_m;
      // Eigen's slerp takes the shorter arc (it flips the sign of q1 when q0 . q1 < 0).
      T.q = a.T_world_body.q.normalized().slerp(s, b.T_world_body.q.normalized()).normalized();
      out.pairs.push_back({e.stamp_ns, e.T_world_body, T});
    }
    return out;
  }

  // kNearest, one-to-one: the nearest true pose of each estimate; conflicts go to the nearer estimate.
  constexpr std::size_t kNone = std::numeric_limits<std::size_t>::max();
  std::vector<std::size_t> claim(estimate.size(), kNone);
  std::vector<std::size_t> owner(truth.size(), kNone);
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    const uint64_t t = estimate[i].stamp_ns;
    auto it = std::lower_bound(truth.begin(), truth.end(), t, stamp_less);
    std::size_t best = kNone;
    uint64_t best_dt = std::numeric_limits<uint64_t>::max();
    if (it != truth.end()) {
      best = static_cast<std::size_t>(it - truth.begin());
      best_dt = it->stamp_ns - t;
    }
    if (it != truth.begin() && t - (it - 1)->stamp_ns < best_dt) {
      best = static_cast<std::size_t>(it - 1 - truth.begin());
      best_dt = t - (it - 1)->stamp_ns;
    }
    if (best == kNone || best_dt > options.max_time_difference_ns) continue;
    const std::size_t other = owner[best];
    if (other != kNone && abs_diff(estimate[other].stamp_ns, truth[best].stamp_ns) <= best_dt) continue;
    if (other != kNone) claim[other] = kNone;
    owner[best] = i;
    claim[i] = best;
  }
  for (std::size_t i = 0; i < estimate.size(); ++i) {
    if (claim[i] == kNone) {
      ++out.unmatched_estimates;
    } else {
      out.pairs.push_back({estimate[i].stamp_ns, estimate[i].T_world_body, truth[claim[i]].T_world_body});
    }
  }
  return out;
}

// ----- alignment --------------------------------------------------------------------------------------

Eigen::Vector3d AlignmentTransform::apply(const Eigen::Vector3d& x) const {
  return scale * (T_truth_estimate.q * x) + T_truth_estimate.p_m;
}

geo::Pose3 AlignmentTransform::apply(const geo::Pose3& T) const {
  geo::Pose3 out;
  out.q = (T_truth_estimate.q * T.q).normalized();
  out.p_m = apply(T.p_m);
  return out;
}

nlohmann::ordered_json AlignmentTransform::to_json() const {
  nlohmann::ordered_json j;
  const Eigen::Quaterniond& q = T_truth_estimate.q;
  j["translation_m"] = json_vector(T_truth_estimate.p_m);
  j["rotation_xyzw"] = {json_number(q.x()), json_number(q.y()), json_number(q.z()), json_number(q.w())};
  j["rotation_angle_rad"] = json_number(rotation_angle(q));
  j["scale"] = json_number(scale);
  return j;
}

AlignmentTransform align(std::span<const PosePair> all_pairs, Alignment method, std::size_t max_pairs) {
  const std::span<const PosePair> pairs =
      max_pairs == 0 || max_pairs >= all_pairs.size() ? all_pairs : all_pairs.first(max_pairs);
  const std::size_t needed = method == Alignment::kNone      ? 0
                             : method == Alignment::kOrigin  ? 1
                             : method == Alignment::kFourDof ? 2
                                                             : 3;
  if (pairs.size() < needed) {
    throw core::InputError("", std::nullopt,
                           "eval.trajectory: " + std::to_string(pairs.size()) + " associated poses, " +
                               to_string(method) + " alignment needs at least " + std::to_string(needed));
  }
  AlignmentTransform S;
  switch (method) {
    case Alignment::kNone:
      return S;
    case Alignment::kOrigin: {
      // S = T_truth_0 T_est_0^-1 maps the first estimated pose exactly onto the first true pose.
      S.T_truth_estimate = pairs.front().truth * pairs.front().estimate.inverse();
      return S;
    }
    case Alignment::kSE3:
    case Alignment::kSim3: {
      Eigen::Matrix3Xd x(3, static_cast<Eigen::Index>(pairs.size())), y(3, x.cols());
      for (std::size_t i = 0; i < pairs.size(); ++i) {
        x.col(static_cast<Eigen::Index>(i)) = pairs[i].estimate.p_m;
        y.col(static_cast<Eigen::Index>(i)) = pairs[i].truth.p_m;
      }
      // Eigen::umeyama implements the closed form in the header: y ~ [sR t] x.
      const Eigen::Matrix4d T = Eigen::umeyama(x, y, method == Alignment::kSim3);
      const Eigen::Matrix3d sR = T.topLeftCorner<3, 3>();
      S.scale = method == Alignment::kSim3 ? std::cbrt(sR.determinant()) : 1.0;
      S.T_truth_estimate.q = Eigen::Quaterniond(Eigen::Matrix3d(sR / S.scale)).normalized();
      S.T_truth_estimate.p_m = T.topRightCorner<3, 1>();
      return S;
    }
    case Alignment::kFourDof: {
      Eigen::Vector3d x_bar = Eigen::Vector3d::Zero(), y_bar = Eigen::Vector3d::Zero();
      for (const PosePair& p : pairs) {
        x_bar += p.estimate.p_m;
        y_bar += p.truth.p_m;
      }
      x_bar /= static_cast<double>(pairs.size());
      y_bar /= static_cast<double>(pairs.size());
      double c = 0.0, s = 0.0;
      for (const PosePair& p : pairs) {
        const Eigen::Vector3d a = p.estimate.p_m - x_bar, b = p.truth.p_m - y_bar;
        c += a.x() * b.x() + a.y() * b.y();
        s += a.x() * b.y() - a.y() * b.x();
      }
      // All positions on one vertical line: the yaw is not observable from positions; keep it at 0.
      const double theta = (c == 0.0 && s == 0.0) ? 0.0 : std::atan2(s, c);
      S.T_truth_estimate.q = Eigen::Quaterniond(Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()));
      S.T_truth_estimate.p_m = y_bar - S.T_truth_estimate.q * x_bar;
      return S;
    }
  }
  return S;
}

// ----- ATE --------------------------------------------------------------------------------------------

AteResult absolute_trajectory_error(std::span<const PosePair> pairs, const AlignmentTransform& transform,
                                    Alignment alignment) {
  AteResult r;
  r.alignment = alignment;
  r.transform = transform;
  std::vector<double> horizontal, vertical;
  r.translation_error_m.reserve(pairs.size());
  r.rotation_error_rad.reserve(pairs.size());
  for (const PosePair& p : pairs) {
    const geo::Pose3 Q = transform.apply(p.estimate);
    const Eigen::Vector3d d = p.truth.p_m - Q.p_m;
    r.translation_error_m.push_back(d.norm());
    horizontal.push_back(d.head<2>().norm());
    vertical.push_back(std::abs(d.z()));
    r.rotation_error_rad.push_back(rotation_angle(p.truth.q.conjugate() * Q.q));
  }
  r.translation_m = ErrorStats::of(r.translation_error_m);
  r.horizontal_m = ErrorStats::of(horizontal);
  r.vertical_m = ErrorStats::of(vertical);
  r.rotation_rad = ErrorStats::of(r.rotation_error_rad);
  return r;
}

void AteResult::append_rows(std::vector<MetricRow>& rows) const {
  rows.push_back({"ate.alignment", to_string(alignment), {}});
  if (alignment == Alignment::kSim3) rows.push_back(row("ate.alignment.scale", transform.scale));
  translation_m.append_rows(rows, "ate.translation", "m");
  rows.push_back(row("ate.horizontal.rmse", horizontal_m.rmse, "m"));
  rows.push_back(row("ate.vertical.rmse", vertical_m.rmse, "m"));
  rotation_rad.append_rows(rows, "ate.rotation", "rad");
}

nlohmann::ordered_json AteResult::to_json() const {
  nlohmann::ordered_json j;
  j["alignment"] = to_string(alignment);
  j["transform"] = transform.to_json();
  j["translation_m"] = translation_m.to_json();
  j["horizontal_m"] = horizontal_m.to_json();
  j["vertical_m"] = vertical_m.to_json();
  j["rotation_rad"] = rotation_rad.to_json();
  return j;
}

// ----- RPE --------------------------------------------------------------------------------------------

RpeResult relative_pose_error(std::span<const PosePair> pairs, const RpeOptions& options,
                              const AlignmentTransform& transform) {
  options.validate();
  RpeResult r;
  r.options = options;
  const std::size_t n = pairs.size();
  std::vector<geo::Pose3> Q(n);
  std::vector<double> along(n, 0.0);  // cumulative true path length, or time in seconds
  for (std::size_t i = 0; i < n; ++i) {
    Q[i] = transform.apply(pairs[i].estimate);
    if (options.unit == RpeUnit::kSeconds) {
      along[i] = static_cast<double>(pairs[i].stamp_ns - pairs.front().stamp_ns) / kNsPerS;
    } else if (i > 0) {
      along[i] = along[i - 1] + (pairs[i].truth.p_m - pairs[i - 1].truth.p_m).norm();
    }
  }
  std::vector<double> trans, rot, drift;
  std::size_t j = 0;
  for (std::size_t i = 0; i < n; ++i) {
    // along[] is non-decreasing, so j only moves forward.
    j = std::max(j, i + 1);
    while (j < n && along[j] - along[i] < options.delta) ++j;
    if (j >= n) break;
    const double interval = along[j] - along[i];
    if (interval > 2.0 * options.delta) continue;
    const geo::Pose3 dP = geo::relative(pairs[i].truth, pairs[j].truth);
    const geo::Pose3 dQ = geo::relative(Q[i], Q[j]);
    const geo::Pose3 E = dP.inverse() * dQ;
    trans.push_back(E.p_m.norm());
    rot.push_back(rotation_angle(E.q));
    if (options.unit == RpeUnit::kMetres) drift.push_back(100.0 * E.p_m.norm() / interval);
  }
  r.translation_m = ErrorStats::of(trans);
  r.rotation_rad = ErrorStats::of(rot);
  r.drift_percent = ErrorStats::of(drift);
  return r;
}

void RpeResult::append_rows(std::vector<MetricRow>& rows) const {
  const std::string p = "rpe[" + options.label() + "]";
  rows.push_back(count_row(p + ".pairs", translation_m.count));
  translation_m.append_rows(rows, p + ".translation", "m");
  rotation_rad.append_rows(rows, p + ".rotation", "rad");
  if (options.unit == RpeUnit::kMetres) rows.push_back(row(p + ".drift.mean", drift_percent.mean, "%"));
}

nlohmann::ordered_json RpeResult::to_json() const {
  nlohmann::ordered_json j;
  j["delta"] = options.delta;
  j["unit"] = unit_name(options.unit);
  j["pairs"] = translation_m.count;
  j["translation_m"] = translation_m.to_json();
  j["rotation_rad"] = rotation_rad.to_json();
  if (options.unit == RpeUnit::kMetres) j["drift_percent"] = drift_percent.to_json();
  return j;
}

// ----- all at once ------------------------------------------------------------------------------------

TrajectoryResult evaluate_trajectory(const Trajectory& estimate, const Trajectory& truth,
                                     const TrajectoryEvalOptions& options) {
  options.validate();
  TrajectoryResult r;
  r.estimate_poses = estimate.size();
  r.truth_poses = truth.size();
  const Association assoc = associate(estimate, truth, options.association);
  r.associated = assoc.pairs.size();
  r.unmatched_estimates = assoc.unmatched_estimates;
  if (assoc.pairs.empty()) {
    throw core::InputError("", std::nullopt,
                           "eval.trajectory: no estimated pose associates with the truth (" +
                               std::to_string(estimate.size()) + " estimated, " +
                               std::to_string(truth.size()) + " true poses)");
  }
  const AlignmentTransform S = align(assoc.pairs, options.alignment, options.alignment_pairs);
  r.ate = absolute_trajectory_error(assoc.pairs, S, options.alignment);
  for (const RpeOptions& o : options.rpe) r.rpe.push_back(relative_pose_error(assoc.pairs, o, S));
  return r;
}

std::vector<MetricRow> TrajectoryResult::rows() const {
  std::vector<MetricRow> rows;
  rows.push_back(count_row("trajectory.estimate_poses", estimate_poses));
  rows.push_back(count_row("trajectory.truth_poses", truth_poses));
  rows.push_back(count_row("trajectory.associated", associated));
  rows.push_back(count_row("trajectory.unmatched_estimates", unmatched_estimates));
  ate.append_rows(rows);
  for (const RpeResult& r : rpe) r.append_rows(rows);
  return rows;
}

nlohmann::ordered_json TrajectoryResult::to_json() const {
  nlohmann::ordered_json j;
  j["estimate_poses"] = estimate_poses;
  j["truth_poses"] = truth_poses;
  j["associated"] = associated;
  j["unmatched_estimates"] = unmatched_estimates;
  j["ate"] = ate.to_json();
  j["rpe"] = nlohmann::ordered_json::array();
  for (const RpeResult& r : rpe) j["rpe"].push_back(r.to_json());
  return j;
}

}  // namespace auvkit::eval
