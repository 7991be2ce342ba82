#include "posegraph/mission_graph.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"
#include "geo/rotation.h"

namespace auvkit::posegraph {
namespace {

constexpr const char* kStage = "mission graph: ";

// b - a in seconds. The difference is taken in integers: a stamp near 1.8e18 ns as a double is only
// good to 256 ns.
double seconds_between(std::uint64_t a_ns, std::uint64_t b_ns) {
  return b_ns >= a_ns ? static_cast<double>(b_ns - a_ns) * 1e-9 : -static_cast<double>(a_ns - b_ns) * 1e-9;
}

template <class Sample>
std::vector<Sample> sorted_copy(const std::vector<Sample>& in) {
  std::vector<Sample> out = in;
  std::stable_sort(out.begin(), out.end(),
                   [](const Sample& a, const Sample& b) { return a.stamp_ns < b.stamp_ns; });
  return out;
}

// Index of the sample nearest t, or nullopt when none is within max_offset_s.
template <class Sample>
std::optional<std::size_t> nearest(const std::vector<Sample>& samples, std::uint64_t t, double max_offset_s) {
  if (samples.empty()) return std::nullopt;
  auto it = std::lower_bound(samples.begin(), samples.end(), t,
                             [](const Sample& s, std::uint64_t v) { return s.stamp_ns < v; });
  std::size_t best =
      it == samples.end() ? samples.size() - 1 : static_cast<std::size_t>(it - samples.begin());
  if (it != samples.begin() && it != samples.end()) {
    const std::size_t before = best - 1;
    if (std::abs(seconds_between(samples[before].stamp_ns, t)) <=
        std::abs(seconds_between(samples[best].stamp_ns, t)))
      best = before;
  }
  if (std::abs(seconds_between(samples[best].stamp_ns, t)) > max_offset_s) return std::nullopt;
  return best;
}

// Depth at t: linear between the bracketing samples when they are close enough, else the nearest.
std::optional<double> depth_at(const std::vector<DepthSample>& depth, std::uint64_t t, double max_offset_s) {
  auto it = std::lower_bound(depth.begin(), depth.end(), t,
                             [](const DepthSample& s, std::uint64_t v) { return s.stamp_ns < v; });
  if (it != depth.end() && it != depth.begin()) {
    const auto& a = *(it - 1);
    const auto& b = *it;
    const double span = seconds_between(a.stamp_ns, b.stamp_ns);
    if (span <= 2 * max_offset_s && span > 0) {
      const double s = seconds_between(a.stamp_ns, t) / span;
      return (1 - s) * a.depth_m + s * b.depth_m;
    }
  }
  const auto k = nearest(depth, t, max_offset_s);
  if (!k) return std::nullopt;
  return depth[*k].depth_m;
}

struct AttitudeSigmas {
  double roll = 0, pitch = 0, heading = 0;
};

// Raises a covariance to at least F = diag(h^2, h^2, v^2) in the generalised sense: with
// W = F^-1/2, the eigenvalues of W C W below 1 become 1, so C' >= F and C' >= C (each direction keeps
// the larger of its own variance and the floor's).
Eigen::Matrix3d floored(const Eigen::Matrix3d& C, double h, double v) {
  const Eigen::Vector3d f(h, h, v);
  const Eigen::Matrix3d W = f.cwiseInverse().asDiagonal();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(W * C * W);
  const Eigen::Vector3d lambda = es.eigenvalues().cwiseMax(1.0);
  const Eigen::Matrix3d Cw = es.eigenvectors() * lambda.asDiagonal() * es.eigenvectors().transpose();
  return f.asDiagonal() * Cw * f.asDiagonal();
}

std::string sighting_name(const LandmarkSighting& s) {
  return "sighting " + (s.source.empty() ? std::string("?") : s.source) + " #" +
         std::to_string(s.detection_id);
}

// A landmark while associating: a Kalman estimate of its world position from the sightings so far.
struct LandmarkTrack {
  Eigen::Vector3d p_world_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d P = Eigen::Matrix3d::Identity();
  double last_distance_m = 0.0;  // dead-reckoned distance travelled at the last sighting
  std::optional<std::uint64_t> track_id;
  std::vector<std::size_t> members;  // indices into the sorted sightings
};

}  // namespace

std::optional<std::string> MissionGraphOptions::check() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0; };
  auto fmt = [](const char* name, double v, const char* rule) {
    std::ostringstream s;
    s << "mission." << name << " = " << v << ", must be " << rule;
    return s.str();
  };
  if (!positive(keyframe_distance_m)) return fmt("keyframe_distance_m", keyframe_distance_m, "> 0");
  if (!positive(keyframe_max_interval_s))
    return fmt("keyframe_max_interval_s", keyframe_max_interval_s, "> 0");
  if (!positive(dvl_sigma_mps)) return fmt("dvl_sigma_mps", dvl_sigma_mps, "> 0");
  if (!positive(dvl_gap_sigma_mps)) return fmt("dvl_gap_sigma_mps", dvl_gap_sigma_mps, "> 0");
  if (!positive(imu_gap_sigma_mps)) return fmt("imu_gap_sigma_mps", imu_gap_sigma_mps, "> 0");
  if (!positive(imu_max_spacing_s)) return fmt("imu_max_spacing_s", imu_max_spacing_s, "> 0");
  if (!positive(gravity_mps2)) return fmt("gravity_mps2", gravity_mps2, "> 0");
  if (!std::isfinite(heading_random_walk_rad_per_sqrt_s) || heading_random_walk_rad_per_sqrt_s < 0)
    return fmt("heading_random_walk_rad_per_sqrt_s", heading_random_walk_rad_per_sqrt_s, ">= 0");
  if (!positive(attitude_sigma_floor_rad))
    return fmt("attitude_sigma_floor_rad", attitude_sigma_floor_rad, "> 0");
  if (!positive(depth_sigma_m)) return fmt("depth_sigma_m", depth_sigma_m, "> 0");
  if (!positive(fix_default_sigma_m)) return fmt("fix_default_sigma_m", fix_default_sigma_m, "> 0");
  if (!std::isfinite(fix_max_time_offset_s) || fix_max_time_offset_s < 0)
    return fmt("fix_max_time_offset_s", fix_max_time_offset_s, ">= 0");
  if (!std::isfinite(sample_max_time_offset_s) || sample_max_time_offset_s < 0)
    return fmt("sample_max_time_offset_s", sample_max_time_offset_s, ">= 0");
  if (!(landmark_gate_probability > 0 && landmark_gate_probability < 1))
    return fmt("landmark_gate_probability", landmark_gate_probability, "in (0, 1)");
  if (!std::isfinite(landmark_ambiguity_margin) || landmark_ambiguity_margin < 0)
    return fmt("landmark_ambiguity_margin", landmark_ambiguity_margin, ">= 0");
  if (!std::isfinite(landmark_drift_fraction) || landmark_drift_fraction < 0)
    return fmt("landmark_drift_fraction", landmark_drift_fraction, ">= 0");
  if (landmark_min_sightings < 1) return fmt("landmark_min_sightings", landmark_min_sightings, ">= 1");
  if (!positive(landmark_sigma_floor_horizontal_m))
    return fmt("landmark_sigma_floor_horizontal_m", landmark_sigma_floor_horizontal_m, "> 0");
  if (!positive(landmark_sigma_floor_vertical_m))
    return fmt("landmark_sigma_floor_vertical_m", landmark_sigma_floor_vertical_m, "> 0");
  if (!std::isfinite(sighting_max_time_offset_s) || sighting_max_time_offset_s < 0)
    return fmt("sighting_max_time_offset_s", sighting_max_time_offset_s, ">= 0");
  return std::nullopt;
}

Eigen::Quaterniond attitude_at(const std::vector<AttitudeSample>& attitude, std::uint64_t t) {
  auto q_of = [](const AttitudeSample& a) {
    return geo::from_roll_pitch_yaw(a.roll_rad, a.pitch_rad, a.heading_rad);
  };
  auto it = std::lower_bound(attitude.begin(), attitude.end(), t,
                             [](const AttitudeSample& s, std::uint64_t v) { return s.stamp_ns < v; });
  if (it == attitude.end()) return q_of(attitude.back());
  if (it == attitude.begin() || it->stamp_ns == t) return q_of(*it);
  const auto& a = *(it - 1);
  const double s = seconds_between(a.stamp_ns, t) / seconds_between(a.stamp_ns, it->stamp_ns);
  return q_of(a).slerp(s, q_of(*it)).normalized();  // Eigen's slerp takes the shorter arc
}

// The IMU across a DVL gap from t0 (velocity v0, world) to t1 (velocity v1): the displacement from t0 at
// each of `stamps` (ascending, in (t0, t1]), or nullopt when the IMU samples do not cover the gap with
// spacing <= max_spacing_s. With a = R_world_body f + (0, 0, g) integrated by trapezoids from v0, the raw
// velocity ends at v_raw(T) != v1 (bias, gravity leak); the drift is removed linearly,
//   v(tau) = v_raw(tau) + c tau,   c = (v1 - v_raw(T)) / T,   s(tau) = s_raw(tau) + c tau^2 / 2.
std::optional<std::vector<Eigen::Vector3d>> imu_bridge(const std::vector<ImuSample>& imu,
                                                       const std::vector<AttitudeSample>& att,
                                                       std::uint64_t t0, const Eigen::Vector3d& v0,
                                                       std::uint64_t t1, const Eigen::Vector3d& v1,
                                                       const std::vector<std::uint64_t>& stamps,
                                                       const MissionGraphOptions& o) {
  if (imu.size() < 2 || t1 <= t0) return std::nullopt;
  auto after = [&](std::uint64_t t) {
    return std::lower_bound(imu.begin(), imu.end(), t,
                            [](const ImuSample& a, std::uint64_t x) { return a.stamp_ns < x; });
  };
  // Coverage: a sample within max_spacing of both ends, and no wider hole in between.
  auto first = after(t0);
  if (first != imu.begin() && (first == imu.end() || first->stamp_ns > t0)) --first;
  auto last = after(t1);
  if (last == imu.end()) --last;
  if (std::abs(seconds_between(first->stamp_ns, t0)) > o.imu_max_spacing_s ||
      std::abs(seconds_between(last->stamp_ns, t1)) > o.imu_max_spacing_s)
    return std::nullopt;
  for (auto it = first; it != last; ++it)
    if (seconds_between(it->stamp_ns, std::next(it)->stamp_ns) > o.imu_max_spacing_s) return std::nullopt;

  // Specific force at t, linear between samples (held beyond the ends).
  auto force_at = [&](std::uint64_t t) -> Eigen::Vector3d {
    auto hi = after(t);
    if (hi == imu.begin()) return hi->f_body_mps2;
    if (hi == imu.end()) return std::prev(hi)->f_body_mps2;
    auto lo = std::prev(hi);
    const double span = static_cast<double>(hi->stamp_ns - lo->stamp_ns);
    const double w = span > 0 ? static_cast<double>(t - lo->stamp_ns) / span : 0.0;
    return (1 - w) * lo->f_body_mps2 + w * hi->f_body_mps2;
  };
  // Nodes: both ends, the IMU samples and the wanted stamps in between.
  std::vector<std::uint64_t> nodes{t0, t1};
  for (auto it = first; it <= last; ++it)
    if (it->stamp_ns > t0 && it->stamp_ns < t1) nodes.push_back(it->stamp_ns);
  for (auto t : stamps)
    if (t > t0 && t < t1) nodes.push_back(t);
  std::sort(nodes.begin(), nodes.end());
  nodes.erase(std::unique(nodes.begin(), nodes.end()), nodes.end());

  const Eigen::Vector3d g(0, 0, o.gravity_mps2);
  std::vector<Eigen::Vector3d> s_raw(nodes.size(), Eigen::Vector3d::Zero());
  Eigen::Vector3d v = v0;
  Eigen::Vector3d a = attitude_at(att, t0) * force_at(t0) + g;
  for (std::size_t i = 1; i < nodes.size(); ++i) {
    const double dt = seconds_between(nodes[i - 1], nodes[i]);
    const Eigen::Vector3d a_next = attitude_at(att, nodes[i]) * force_at(nodes[i]) + g;
    const Eigen::Vector3d v_next = v + 0.5 * (a + a_next) * dt;
    s_raw[i] = s_raw[i - 1] + 0.5 * (v + v_next) * dt;
    v = v_next;
    a = a_next;
  }
  const double T = seconds_between(t0, t1);
  const Eigen::Vector3d c = (v1 - v) / T;
  std::vector<Eigen::Vector3d> out;
  out.reserve(stamps.size());
  for (auto t : stamps) {
    const auto i = static_cast<std::size_t>(std::lower_bound(nodes.begin(), nodes.end(), t) - nodes.begin());
    const double tau = seconds_between(t0, t);
    out.push_back(s_raw[std::min(i, nodes.size() - 1)] + 0.5 * c * tau * tau);
  }
  return out;
}

MissionGraph build_mission_graph(const MissionInputs& in, const MissionGraphOptions& o) {
  if (auto e = o.check()) throw core::UsageError(kStage + *e);
  if (in.dvl.empty()) throw core::InputError("mission", std::nullopt, std::string(kStage) + "no DVL samples");
  if (in.attitude.empty())
    throw core::InputError("mission", std::nullopt, std::string(kStage) + "no attitude samples");
  const auto dvl = sorted_copy(in.dvl);
  const auto att = sorted_copy(in.attitude);
  const auto depth = sorted_copy(in.depth);
  const auto fixes = sorted_copy(in.fixes);
  const auto imu = sorted_copy(in.imu);
  const std::size_t n = dvl.size();

  MissionGraph out;

  // ---------------------------------------------------------------- dead reckoning at every DVL sample
  //   p_k = p_{k-1} + (R_{k-1} v_{k-1} + R_k v_k) / 2 dt     (trapezoid; R from the slerped AHRS)
  // Across samples without bottom lock: inside the gap the last valid velocity is held; the first valid
  // sample after it takes the trapezoid over the whole gap (the velocities either side), with the gap's own
  // variance (dvl_gap_sigma_mps T_gap)^2. Samples before the first valid one do not move.
  // cum_var[k]: the integrated white velocity noise, sum sigma_v^2 dt^2, per axis (m^2), plus the gaps'.
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  {
    const FixSample* start = nullptr;
    for (const auto& f : fixes)
      if (seconds_between(dvl.front().stamp_ns, f.stamp_ns) <= o.fix_max_time_offset_s) start = &f;
    if (start) {
      p = start->p_world_m;
      out.dead_reckoning_started_at_fix = true;
      if (!start->has_depth)
        p.z() = depth_at(depth, dvl.front().stamp_ns, o.sample_max_time_offset_s).value_or(0.0);
    }
  }
  std::vector<double> cum_dist(n, 0.0), cum_var(n, 0.0);
  std::vector<Eigen::Vector3d> v_world(n, Eigen::Vector3d::Zero());
  std::vector<bool> depth_in_dr(n, false);
  out.dead_reckoning.reserve(n);
  std::size_t last_valid = n;  // the last sample with bottom lock so far (n: none yet)
  Eigen::Vector3d p_last_valid = p;
  auto advance = [&](const Eigen::Vector3d& step) {
    p = p_last_valid;
    if (o.dr_depth_from_sensor)
      p.head<2>() += step.head<2>();
    else
      p += step;
  };
  for (std::size_t k = 0; k < n; ++k) {
    const Eigen::Quaterniond q = attitude_at(att, dvl[k].stamp_ns);
    const double sigma = dvl[k].sigma_mps > 0 ? dvl[k].sigma_mps : o.dvl_sigma_mps;
    if (dvl[k].valid) v_world[k] = q * dvl[k].v_body_mps;
    if (k > 0) {
      cum_dist[k] = cum_dist[k - 1];
      cum_var[k] = cum_var[k - 1];
    }
    if (last_valid < n) {
      const double dt = seconds_between(dvl[last_valid].stamp_ns, dvl[k].stamp_ns);
      const double gap_var = o.dvl_gap_sigma_mps * o.dvl_gap_sigma_mps * dt * dt;
      const bool closes_gap = dvl[k].valid && last_valid + 1 < k;
      std::optional<std::vector<Eigen::Vector3d>> bridge;
      if (closes_gap) {
        ++out.dvl_gaps;
        if (o.imu_gap_bridge) {
          std::vector<std::uint64_t> stamps;
          for (std::size_t j = last_valid + 1; j <= k; ++j) stamps.push_back(dvl[j].stamp_ns);
          bridge = imu_bridge(imu, att, dvl[last_valid].stamp_ns, v_world[last_valid], dvl[k].stamp_ns,
                              v_world[k], stamps, o);
        }
      }
      if (bridge) {
        // Redo the gap's samples on the IMU's path (they were placed on the held velocity), then k.
        ++out.dvl_gaps_bridged_by_imu;
        const double imu_sigma = o.imu_gap_sigma_mps;
        Eigen::Vector3d prev = Eigen::Vector3d::Zero();
        for (std::size_t j = last_valid + 1; j < k; ++j) {
          const Eigen::Vector3d& d = (*bridge)[j - last_valid - 1];
          Eigen::Vector3d& pj = out.dead_reckoning[j].second.p_m;
          if (o.dr_depth_from_sensor)
            pj.head<2>() = p_last_valid.head<2>() + d.head<2>();
          else
            pj = p_last_valid + d;
          const double tau = seconds_between(dvl[last_valid].stamp_ns, dvl[j].stamp_ns);
          cum_dist[j] = (j == last_valid + 1 ? cum_dist[last_valid] : cum_dist[j - 1]) + (d - prev).norm();
          cum_var[j] = cum_var[last_valid] + imu_sigma * imu_sigma * tau * tau;
          prev = d;
        }
        const Eigen::Vector3d& step = bridge->back();
        advance(step);
        cum_dist[k] = cum_dist[k - 1] + (step - prev).norm();
        cum_var[k] = cum_var[last_valid] + sigma * sigma * dt * dt + imu_sigma * imu_sigma * dt * dt;
      } else if (dvl[k].valid) {
        // The trapezoid from the last valid sample: k - 1, or the far side of a gap.
        const Eigen::Vector3d step = 0.5 * (v_world[last_valid] + v_world[k]) * dt;
        advance(step);
        cum_dist[k] = cum_dist[last_valid] + step.norm();
        cum_var[k] = cum_var[last_valid] + sigma * sigma * dt * dt + (closes_gap ? gap_var : 0.0);
      } else {
        // In a gap: the last valid velocity held, its error growing with the gap.
        const Eigen::Vector3d step = v_world[last_valid] * dt;
        advance(step);
        cum_dist[k] = cum_dist[last_valid] + step.norm();
        cum_var[k] = cum_var[last_valid] + gap_var;
      }
    }
    if (o.dr_depth_from_sensor) {
      if (auto z = depth_at(depth, dvl[k].stamp_ns, o.sample_max_time_offset_s)) {
        p.z() = *z;
        depth_in_dr[k] = true;
      }
    }
    if (dvl[k].valid) {
      last_valid = k;
      p_last_valid = p;
    }
    geo::Pose3 T;
    T.q = q;
    T.p_m = p;
    out.dead_reckoning.emplace_back(dvl[k].stamp_ns, T);
  }

  // ---------------------------------------------------------------- keyframes
  // Forced at the first and last samples and at the DVL sample nearest each usable fix (so a fix binds
  // a keyframe within half a DVL period); otherwise every keyframe_distance_m or keyframe_max_interval_s.
  std::vector<bool> forced(n, false);
  forced.front() = forced.back() = true;
  std::vector<std::optional<std::size_t>> fix_sample(fixes.size());
  if (o.use_fixes) {
    for (std::size_t i = 0; i < fixes.size(); ++i) {
      fix_sample[i] = nearest(dvl, fixes[i].stamp_ns, o.fix_max_time_offset_s);
      if (fix_sample[i])
        forced[*fix_sample[i]] = true;
      else
        ++out.fixes_skipped;
    }
  }

  // ---------------------------------------------------------------- landmark association
  // In time order, at the dead-reckoned pose of each sighting (position linear between DVL samples,
  // rotation the slerped AHRS, as the DR itself):
  //   z = T_world_body(t) p_body,  R = R_world_body C_body R_world_body^T   (C floored, see options)
  // A landmark keeps a Kalman estimate (p, P). Before a sighting is compared with it, P grows by the
  // dead reckoning's drift since the landmark's last sighting, (f d)^2 on the horizontal axes (d = the
  // distance travelled, f = landmark_drift_fraction): a revisit an hour later is gated as widely as the
  // navigation can be wrong by then. d2 = v^T (P + R)^-1 v, v = z - p, against the chi-square (3 dof)
  // quantile. A tracked sighting joins its track's landmark whatever the gate says (the tracker saw the
  // sequence); an untracked one joins the nearest landmark in the gate unless a second one is within
  // landmark_ambiguity_margin of it (then it is dropped: a wrong association bends the trajectory, a
  // dropped one only loses a constraint).
  std::vector<std::size_t> order(in.sightings.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return in.sightings[a].stamp_ns < in.sightings[b].stamp_ns;
  });
  struct Placed {
    std::size_t input = 0;                // index into in.sightings
    std::size_t dvl = 0;                  // nearest DVL sample: the keyframe it binds
    geo::Pose3 T_world_body;              // dead-reckoned at the sighting's stamp
    Eigen::Matrix3d C_body;               // floored covariance
    std::optional<std::size_t> landmark;  // index into tracks
  };
  std::vector<Placed> placed;
  std::vector<LandmarkTrack> tracks;
  out.landmarks.sightings = in.sightings.size();
  out.sighting_landmark.assign(in.sightings.size(), std::nullopt);
  if (o.use_landmarks && !in.sightings.empty()) {
    const double gate = core::chi_square_quantile(o.landmark_gate_probability, 3);
    auto dr_at = [&](std::uint64_t t, double& distance_m) {
      geo::Pose3 T;
      T.q = attitude_at(att, t);
      auto it = std::lower_bound(dvl.begin(), dvl.end(), t,
                                 [](const DvlSample& x, std::uint64_t v) { return x.stamp_ns < v; });
      if (it == dvl.begin() || it == dvl.end()) {
        const std::size_t k = it == dvl.begin() ? 0 : n - 1;
        T.p_m = out.dead_reckoning[k].second.p_m;
        distance_m = cum_dist[k];
        return T;
      }
      const std::size_t k = static_cast<std::size_t>(it - dvl.begin());
      const double s =
          seconds_between(dvl[k - 1].stamp_ns, t) / seconds_between(dvl[k - 1].stamp_ns, dvl[k].stamp_ns);
      T.p_m = (1 - s) * out.dead_reckoning[k - 1].second.p_m + s * out.dead_reckoning[k].second.p_m;
      distance_m = (1 - s) * cum_dist[k - 1] + s * cum_dist[k];
      return T;
    };
    for (const std::size_t i : order) {
      const LandmarkSighting& sg = in.sightings[i];
      Eigen::LLT<Eigen::Matrix3d> llt(sg.covariance);
      if (!sg.p_body_m.allFinite() || !sg.covariance.allFinite() || llt.info() != Eigen::Success ||
          (sg.covariance - sg.covariance.transpose()).norm() > 1e-9 * (1 + sg.covariance.norm()))
        throw core::InputError("mission", std::nullopt,
                               std::string(kStage) + sighting_name(sg) +
                                   ": position or covariance not finite, or covariance not symmetric "
                                   "positive definite");
      const auto k = nearest(dvl, sg.stamp_ns, o.sighting_max_time_offset_s);
      if (!k) {
        ++out.landmarks.outside_dvl_span;
        continue;
      }
      Placed pl;
      pl.input = i;
      pl.dvl = *k;
      double distance_m = 0;
      pl.T_world_body = dr_at(sg.stamp_ns, distance_m);
      pl.C_body =
          floored(sg.covariance, o.landmark_sigma_floor_horizontal_m, o.landmark_sigma_floor_vertical_m);
      const Eigen::Matrix3d Rwb = pl.T_world_body.q.toRotationMatrix();
      const Eigen::Vector3d z = pl.T_world_body * sg.p_body_m;
      const Eigen::Matrix3d R = Rwb * pl.C_body * Rwb.transpose();
      auto predicted = [&](const LandmarkTrack& l) {
        const double drift = o.landmark_drift_fraction * std::max(0.0, distance_m - l.last_distance_m);
        Eigen::Matrix3d P = l.P;
        P(0, 0) += drift * drift;
        P(1, 1) += drift * drift;
        return P;
      };
      auto d2_of = [&](const LandmarkTrack& l) {
        const Eigen::Vector3d v = z - l.p_world_m;
        return v.dot((predicted(l) + R).ldlt().solve(v));
      };
      std::optional<std::size_t> join;
      if (sg.track_id) {
        for (std::size_t j = 0; j < tracks.size(); ++j)
          if (tracks[j].track_id == sg.track_id) join = j;
        if (join) ++out.landmarks.by_track;
      } else {
        double best = std::numeric_limits<double>::infinity(), second = best;
        std::size_t best_j = 0;
        for (std::size_t j = 0; j < tracks.size(); ++j) {
          const double d2 = d2_of(tracks[j]);
          if (d2 < best) {
            second = best;
            best = d2;
            best_j = j;
          } else if (d2 < second) {
            second = d2;
          }
        }
        if (best < gate) {
          if (second < gate && second - best < o.landmark_ambiguity_margin) {
            ++out.landmarks.ambiguous;
            continue;
          }
          join = best_j;
          ++out.landmarks.by_gate;
        }
      }
      if (join) {
        LandmarkTrack& l = tracks[*join];
        const Eigen::Matrix3d P = predicted(l);
        const Eigen::Matrix3d K = P * (P + R).inverse();
        l.p_world_m += K * (z - l.p_world_m);
        l.P = (Eigen::Matrix3d::Identity() - K) * P;
        l.P = 0.5 * (l.P + l.P.transpose());
        l.last_distance_m = distance_m;
      } else {
        LandmarkTrack l;
        l.p_world_m = z;
        l.P = R;
        l.last_distance_m = distance_m;
        l.track_id = sg.track_id;
        tracks.push_back(l);
        join = tracks.size() - 1;
        ++out.landmarks.new_landmarks;
      }
      tracks[*join].members.push_back(placed.size());
      pl.landmark = join;
      placed.push_back(pl);
    }
    for (const auto& l : tracks) {
      if (l.members.size() >= static_cast<std::size_t>(o.landmark_min_sightings)) {
        for (const std::size_t m : l.members) forced[placed[m].dvl] = true;
      } else {
        out.landmarks.too_few_sightings += l.members.size();
      }
    }
  }

  std::vector<std::size_t> kf;  // DVL sample index of each keyframe; the keyframe's key is its position
  std::vector<Key> key_of(n, -1);
  for (std::size_t k = 0; k < n; ++k) {
    const bool due = !kf.empty() &&
                     (cum_dist[k] - cum_dist[kf.back()] >= o.keyframe_distance_m ||
                      seconds_between(dvl[kf.back()].stamp_ns, dvl[k].stamp_ns) >= o.keyframe_max_interval_s);
    if (forced[k] || due) {
      key_of[k] = static_cast<Key>(kf.size());
      kf.push_back(k);
    }
  }
  out.keyframes = kf.size();
  const std::size_t fixes_to_use = o.use_fixes ? fixes.size() - out.fixes_skipped : 0;

  auto sigmas_at = [&](std::size_t k) {
    AttitudeSigmas s{o.attitude_sigma_floor_rad, o.attitude_sigma_floor_rad, o.attitude_sigma_floor_rad};
    // The nearest sample's sigmas; none within the window keeps the floor (the attitude was extrapolated).
    if (auto a = nearest(att, dvl[k].stamp_ns, std::numeric_limits<double>::infinity())) {
      const auto& x = att[*a];
      if (x.roll_sigma_rad > 0) s.roll = x.roll_sigma_rad;
      if (x.pitch_sigma_rad > 0) s.pitch = x.pitch_sigma_rad;
      if (x.heading_sigma_rad > 0) s.heading = x.heading_sigma_rad;
    }
    return s;
  };
  auto depth_sigma_at = [&](std::size_t k) {
    auto d = nearest(depth, dvl[k].stamp_ns, o.sample_max_time_offset_s);
    return d && depth[*d].sigma_m > 0 ? depth[*d].sigma_m : o.depth_sigma_m;
  };

  PoseGraph& g = out.graph;
  for (std::size_t i = 0; i < kf.size(); ++i) {
    PoseVertex v;
    v.id = static_cast<Key>(i);
    v.T_world_body = out.dead_reckoning[kf[i]].second;
    v.stamp_ns = dvl[kf[i]].stamp_ns;
    v.fixed = i == 0 && fixes_to_use == 0;  // with fixes, they hold the gauge
    g.add_pose(v);
  }

  // ---------------------------------------------------------------- odometry edges
  // Covariance of T_a_b (block diagonal, tangent order x y z rx ry rz, in a's body axes):
  //   translation  sigma_v^2 sum dt^2 I                                (integrated DVL white noise)
  //              + (|d| sigma_h)^2 n n^T,  n = across track in a's x-y plane   (heading error's lever)
  //              + (sigma_depth_a^2 + sigma_depth_b^2) e_z e_z^T        (when z came from the depth sensor)
  //   rotation     diag(sr_a^2 + sr_b^2, sp_a^2 + sp_b^2, sh_a^2 + sh_b^2) + w^2 T I
  // where sigma_h^2 = sh_a^2 + sh_b^2 + w^2 T: the relative rotation of two absolute AHRS readings plus
  // the random walk w over the interval T. Conservative: a sensor that reports bias + noise in its sigma
  // (auv-sim does) has a bias that cancels in the difference.
  const double w2 = o.heading_random_walk_rad_per_sqrt_s * o.heading_random_walk_rad_per_sqrt_s;
  for (std::size_t i = 0; i + 1 < kf.size(); ++i) {
    const std::size_t a = kf[i], b = kf[i + 1];
    const auto& Ta = out.dead_reckoning[a].second;
    const auto& Tb = out.dead_reckoning[b].second;
    const geo::Pose3 T_ab = geo::relative(Ta, Tb);
    const double T = seconds_between(dvl[a].stamp_ns, dvl[b].stamp_ns);
    const AttitudeSigmas sa = sigmas_at(a), sb = sigmas_at(b);
    const double var_h = sa.heading * sa.heading + sb.heading * sb.heading + w2 * T;

    Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
    const double var_v = std::max(cum_var[b] - cum_var[a], 1e-12);  // > 0 keeps it positive definite
    cov.topLeftCorner<3, 3>() = var_v * Eigen::Matrix3d::Identity();
    const Eigen::Vector3d d = T_ab.p_m;
    const double d_xy = d.head<2>().norm();
    if (d_xy > 1e-9) {
      const Eigen::Vector3d across(-d.y() / d_xy, d.x() / d_xy, 0.0);
      cov.topLeftCorner<3, 3>() += d.squaredNorm() * var_h * across * across.transpose();
    }
    if (depth_in_dr[a] && depth_in_dr[b]) {
      const double s_a = depth_sigma_at(a), s_b = depth_sigma_at(b);
      cov(2, 2) += s_a * s_a + s_b * s_b;
    }
    cov(3, 3) = sa.roll * sa.roll + sb.roll * sb.roll + w2 * T;
    cov(4, 4) = sa.pitch * sa.pitch + sb.pitch * sb.pitch + w2 * T;
    cov(5, 5) = var_h;

    RelativePoseEdge e;
    e.from = static_cast<Key>(i);
    e.to = static_cast<Key>(i + 1);
    e.T_from_to = T_ab;
    e.information = cov.inverse();
    e.kind = EdgeKind::kOdometry;
    e.source.file = "mission odometry " + std::to_string(i) + "->" + std::to_string(i + 1);
    g.edges.push_back(std::move(e));
  }

  // ---------------------------------------------------------------- absolute factors per keyframe
  for (std::size_t i = 0; i < kf.size(); ++i) {
    const std::size_t k = kf[i];
    if (o.use_depth) {
      if (auto d = nearest(depth, dvl[k].stamp_ns, o.sample_max_time_offset_s)) {
        DepthFactor f;
        f.id = static_cast<Key>(i);
        f.depth_m = depth[*d].depth_m;
        f.sigma_m = depth[*d].sigma_m > 0 ? depth[*d].sigma_m : o.depth_sigma_m;
        f.source.file = "mission depth " + std::to_string(i);
        g.depths.push_back(f);
      }
    }
    if (o.use_attitude && nearest(att, dvl[k].stamp_ns, o.sample_max_time_offset_s)) {
      // Roll and pitch of the slerped attitude at the keyframe's stamp (the DR rotation), with the
      // nearest sample's sigmas.
      const auto rpy = geo::roll_pitch_yaw(out.dead_reckoning[k].second.q);
      const AttitudeSigmas s = sigmas_at(k);
      RollPitchFactor f;
      f.id = static_cast<Key>(i);
      f.roll_rad = rpy.roll_rad;
      f.pitch_rad = rpy.pitch_rad;
      f.information = Eigen::Vector2d(1.0 / (s.roll * s.roll), 1.0 / (s.pitch * s.pitch)).asDiagonal();
      f.source.file = "mission attitude " + std::to_string(i);
      g.roll_pitch.push_back(f);
    }
  }

  // ---------------------------------------------------------------- fixes
  // The fix moves to the keyframe's stamp along the DR velocity: p + v_world (t_keyframe - t_fix).
  for (std::size_t i = 0; o.use_fixes && i < fixes.size(); ++i) {
    if (!fix_sample[i]) continue;
    const std::size_t k = *fix_sample[i];
    const FixSample& fx = fixes[i];
    PositionFactor f;
    f.id = key_of[k];
    f.p_world_m = fx.p_world_m + v_world[k] * seconds_between(fx.stamp_ns, dvl[k].stamp_ns);
    f.horizontal_only = !fx.has_depth;
    Eigen::Matrix3d cov = fx.covariance;
    if (f.horizontal_only) {
      // Only the horizontal block matters; keep z well conditioned whatever the source wrote there.
      cov.row(2).setZero();
      cov.col(2).setZero();
      cov(2, 2) = 1.0;
    }
    Eigen::LLT<Eigen::Matrix3d> llt(cov);
    if (!cov.allFinite() || llt.info() != Eigen::Success || cov.diagonal().minCoeff() <= 0) {
      cov = o.fix_default_sigma_m * o.fix_default_sigma_m * Eigen::Matrix3d::Identity();
      ++out.fixes_default_covariance;
    }
    f.information = cov.inverse();
    f.source.file = "mission fix " + std::to_string(i) + " (" + fx.source + ")";
    g.positions.push_back(f);
    ++out.fixes_used;
  }

  // ---------------------------------------------------------------- landmarks and their observations
  // A sighting at t binds the keyframe at its nearest DVL sample k; its point moves into that keyframe's
  // body frame along the dead reckoning (exact to the DR, which is all that is known between them):
  //   p_k = T_world_k^-1 T_world_body(t) p_body,   C_k = R_k_t C_body R_k_t^T,  R_k_t = R_world_k^T R_world_t
  for (std::size_t j = 0; j < tracks.size(); ++j) {
    const LandmarkTrack& l = tracks[j];
    if (l.members.size() < static_cast<std::size_t>(o.landmark_min_sightings)) continue;
    LandmarkVertex lv;
    lv.id = static_cast<Key>(kf.size() + out.landmark_info.size());
    lv.p_world_m = l.p_world_m;
    g.add_landmark(lv);
    LandmarkInfo info;
    info.id = lv.id;
    info.track_id = l.track_id;
    info.sightings = l.members.size();
    const LandmarkSighting& first = in.sightings[placed[l.members.front()].input];
    info.class_name = first.class_name;
    info.first_seen_ns = first.stamp_ns;
    info.last_seen_ns = in.sightings[placed[l.members.back()].input].stamp_ns;
    out.landmark_info.push_back(info);
    for (const std::size_t m : l.members) {
      const Placed& pl = placed[m];
      const LandmarkSighting& sg = in.sightings[pl.input];
      const geo::Pose3& T_world_k = out.dead_reckoning[pl.dvl].second;
      const Eigen::Matrix3d R_k_t = (T_world_k.q.conjugate() * pl.T_world_body.q).toRotationMatrix();
      LandmarkObservation f;
      f.pose = key_of[pl.dvl];
      f.landmark = lv.id;
      f.p_body_m = T_world_k.inverse() * (pl.T_world_body * sg.p_body_m);
      const Eigen::Matrix3d C = R_k_t * pl.C_body * R_k_t.transpose();
      f.information = C.inverse();
      f.information = 0.5 * (f.information + f.information.transpose());
      f.source.file = "mission " + sighting_name(sg) + " -> landmark " + std::to_string(lv.id);
      g.observations.push_back(f);
      out.sighting_landmark[pl.input] = lv.id;
      ++out.landmarks.observations;
    }
  }
  out.landmarks.landmarks_in_graph = out.landmark_info.size();
  return out;
}

}  // namespace auvkit::posegraph
