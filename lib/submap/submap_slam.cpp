#include "submap/submap_slam.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cassert>
#include <cmath>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "core/error.h"
#include "core/statistics.h"
#include "geo/rotation.h"

namespace auvkit::submap {

std::optional<std::string> SubmapSlamOptions::check() const {
  if (auto e = ekf.check()) return e;
  if (auto e = map_association.check()) return "submap.map_association: " + *e;
  if (min_shared < 1) return "submap.min_shared = 0, must be >= 1";
  if (!(fusion_sigma_m > 0.0)) {
    return "submap.fusion_sigma_m = " + std::to_string(fusion_sigma_m) + ", must be > 0";
  }
  if (!(depth_max_time_offset_s >= 0.0)) {
    return "submap.depth_max_time_offset_s = " + std::to_string(depth_max_time_offset_s) + ", must be >= 0";
  }
  if (start_position_m && !start_position_m->allFinite()) {
    return "submap.start_position_m is not finite, must be finite metres";
  }
  return std::nullopt;
}

std::string SubmapSlamResult::brief() const {
  std::ostringstream s;
  s << "submap-slam: " << trajectory.size() << " poses, " << submaps.size() << " submaps, "
    << landmarks.size() << " landmarks, " << loop_candidates.size() << " loop candidates, "
    << loop_closures_fused << " fused, " << local_associations << " local and " << map_associations
    << " map associations, " << sightings_used << " sightings used";
  if (sightings_outside_dvl > 0) s << ", " << sightings_outside_dvl << " outside the DVL's span";
  return s.str();
}

namespace {

using posegraph::LandmarkSighting;

// The global level map: base poses (4) and landmarks (3) in world with their joint covariance.
class GlobalMap {
 public:
  struct Entry {
    bool is_base = false;
    MapLandmark landmark;  // for landmarks
    std::size_t id = 0;    // stable across erasures
  };

  explicit GlobalMap(double fusion_sigma_m) : fusion_sigma_m_(fusion_sigma_m) {}

  void add_first_base(const Eigen::Vector4d& b) {
    append(b, Eigen::Matrix4d::Zero(), Eigen::MatrixXd::Zero(4, x_.size()), {true, {}, next_id_++});
    base_entries_.push_back(0);
  }

  Eigen::Vector4d base(std::size_t k) const { return x_.segment<4>(offset(base_entries_[k])); }
  Eigen::Matrix4d base_covariance(std::size_t k) const {
    const Eigen::Index o = offset(base_entries_[k]);
    return P_.block<4, 4>(o, o);
  }

  // Joins submap k (its base is base k) and associates its landmarks with the map's; fills the loop
  // candidates and returns how many landmarks were merged.
  std::size_t join(const EkfSubmap& sm, std::size_t k, const SubmapSlamOptions& options,
                   std::vector<LoopClosure>& loops) {
    const Eigen::Index ob = offset(base_entries_[k]);
    const Eigen::Vector4d b = x_.segment<4>(ob);
    const Eigen::VectorXd& xl = sm.state();
    const Eigen::MatrixXd& Pl = sm.covariance();
    const Eigen::Index nl = xl.size();
    const Eigen::Matrix3d Rb = rot_z(b(3));
    const Eigen::Matrix3d dRb = rot_z_derivative(b(3));

    // y = f(b, x_local): the new base and the landmarks in world; F_b = dy/db, F_l = dy/dx_local.
    Eigen::VectorXd y(nl);
    Eigen::MatrixXd Fb = Eigen::MatrixXd::Zero(nl, 4);
    Eigen::MatrixXd Fl = Eigen::MatrixXd::Zero(nl, nl);
    for (Eigen::Index o = 0; o < nl; o += 3) {
      // The vehicle block (4) first, then landmark blocks (3): a point part at o, and yaw after it.
      const Eigen::Vector3d p = xl.segment<3>(o);
      y.segment<3>(o) = b.head<3>() + Rb * p;
      Fb.block<3, 3>(o, 0).setIdentity();
      Fb.block<3, 1>(o, 3) = dRb * p;
      Fl.block<3, 3>(o, o) = Rb;
      if (o == 0) {
        y(3) = geo::wrap_pi(b(3) + xl(3));
        Fb(3, 3) = 1.0;
        Fl(3, 3) = 1.0;
        o = 1;  // next landmark starts at 4
      }
    }
    const Eigen::MatrixXd Pyy = Fb * P_.block<4, 4>(ob, ob) * Fb.transpose() + Fl * Pl * Fl.transpose();
    const Eigen::MatrixXd Py_old = Fb * P_.middleRows(ob, 4);

    const std::size_t first_new = entries_.size();
    {
      // Append all of y at once, then split into entries.
      const Eigen::Index n = x_.size();
      x_.conservativeResize(n + nl);
      x_.tail(nl) = y;
      P_.conservativeResize(n + nl, n + nl);
      P_.block(n, 0, nl, n) = Py_old;
      P_.block(0, n, n, nl) = Py_old.transpose();
      P_.block(n, n, nl, nl) = Pyy;
      entries_.push_back({true, {}, next_id_++});
      dims_.push_back(4);
      base_entries_.push_back(first_new);
      local_ids_.emplace_back();
      for (std::size_t j = 0; j < sm.landmark_count(); ++j) {
        Entry e;
        e.id = next_id_++;
        local_ids_[k].push_back(e.id);
        e.landmark.first_submap = k;
        e.landmark.last_submap = k;
        e.landmark.observations = sm.landmarks()[j].observations;
        entries_.push_back(e);
        dims_.push_back(3);
      }
      recompute_offsets();
    }
    return associate(first_new + 1, k, options, loops);
  }

  // An absolute depth reading of base k (world z): pins the chain's depth to the sensor instead of
  // letting the relations' z uncertainty add up.
  void update_base_depth(std::size_t k, double depth_m, double sigma_m) {
    const Eigen::Index o = offset(base_entries_[k]) + 2;
    const double S = P_(o, o) + sigma_m * sigma_m;
    const Eigen::VectorXd K = P_.col(o) / S;
    x_ += K * (depth_m - x_(o));
    P_ -= K * P_.row(o);
    P_ = 0.5 * (P_ + P_.transpose()).eval();
  }

  // Submap k's final state [v | L_1 ...] (its layout when joined) in its base frame as the map now
  // estimates it, with covariance: v = B_k^-1 (+) B_k+1, L_j = B_k^-1 (+) (the landmark's map entry).
  //   t_v = Rz(psi_k)^T (c - b),  yaw_v = psi_k+1 - psi_k,  L_j = Rz(psi_k)^T (w_j - b)
  std::pair<Eigen::VectorXd, Eigen::MatrixXd> local_state(std::size_t k) const {
    const std::vector<std::size_t>& ids = local_ids_[k];
    const Eigen::Index nl = 4 + 3 * static_cast<Eigen::Index>(ids.size());
    // Map entries involved: base k, base k+1, then each landmark's (distinct) entry.
    std::vector<std::size_t> involved = {base_entries_[k], base_entries_[k + 1]};
    std::vector<std::size_t> column(ids.size());
    for (std::size_t j = 0; j < ids.size(); ++j) {
      const std::size_t e = entry_of(ids[j]);
      auto it = std::find(involved.begin(), involved.end(), e);
      column[j] = static_cast<std::size_t>(it - involved.begin());
      if (it == involved.end()) involved.push_back(e);
    }
    std::vector<Eigen::Index> cols;  // column of each involved entry in J
    Eigen::Index m = 0;
    for (std::size_t e : involved) {
      cols.push_back(m);
      m += dims_[e];
    }
    const Eigen::Vector4d b = x_.segment<4>(offset(base_entries_[k]));
    const Eigen::Vector4d c = x_.segment<4>(offset(base_entries_[k + 1]));
    const Eigen::Matrix3d Rt = rot_z(b(3)).transpose();
    const Eigen::Matrix3d dRt = rot_z_derivative(b(3)).transpose();
    Eigen::VectorXd y(nl);
    Eigen::MatrixXd J = Eigen::MatrixXd::Zero(nl, m);
    y.head<3>() = Rt * (c.head<3>() - b.head<3>());
    y(3) = geo::angle_diff(c(3), b(3));
    J.block<3, 3>(0, 0) = -Rt;
    J.block<3, 1>(0, 3) = dRt * (c.head<3>() - b.head<3>());
    J.block<3, 3>(0, cols[1]) = Rt;
    J(3, 3) = -1.0;
    J(3, cols[1] + 3) = 1.0;
    for (std::size_t j = 0; j < ids.size(); ++j) {
      const Eigen::Index r = 4 + 3 * static_cast<Eigen::Index>(j);
      const Eigen::Vector3d w = x_.segment<3>(offset(involved[column[j]]));
      y.segment<3>(r) = Rt * (w - b.head<3>());
      J.block<3, 3>(r, 0) = -Rt;
      J.block<3, 1>(r, 3) = dRt * (w - b.head<3>());
      J.block<3, 3>(r, cols[column[j]]) = Rt;
    }
    Eigen::MatrixXd P_in(m, m);
    for (std::size_t a = 0; a < involved.size(); ++a) {
      for (std::size_t d = 0; d < involved.size(); ++d) {
        P_in.block(cols[a], cols[d], dims_[involved[a]], dims_[involved[d]]) =
            P_.block(offset(involved[a]), offset(involved[d]), dims_[involved[a]], dims_[involved[d]]);
      }
    }
    Eigen::MatrixXd P_local = J * P_in * J.transpose();
    return {y, 0.5 * (P_local + P_local.transpose())};
  }

  std::vector<MapLandmark> landmarks() const {
    std::vector<MapLandmark> out;
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      if (entries_[e].is_base) continue;
      MapLandmark l = entries_[e].landmark;
      const Eigen::Index o = offset(e);
      l.p_world_m = x_.segment<3>(o);
      l.covariance = P_.block<3, 3>(o, o);
      out.push_back(l);
    }
    return out;
  }

 private:
  Eigen::Index offset(std::size_t e) const { return offsets_[e]; }
  std::size_t entry_of(std::size_t id) const {
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      if (entries_[e].id == id) return e;
    }
    throw std::logic_error("submap SLAM: a submap's landmark has no map entry");
  }

  void recompute_offsets() {
    offsets_.resize(entries_.size());
    Eigen::Index o = 0;
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      offsets_[e] = o;
      o += dims_[e];
    }
  }

  void append(const Eigen::VectorXd& v, const Eigen::MatrixXd& cov, const Eigen::MatrixXd& cross,
              const Entry& entry) {
    const Eigen::Index n = x_.size(), d = v.size();
    x_.conservativeResize(n + d);
    x_.tail(d) = v;
    P_.conservativeResize(n + d, n + d);
    P_.block(n, 0, d, n) = cross;
    P_.block(0, n, n, d) = cross.transpose();
    P_.block(n, n, d, d) = cov;
    entries_.push_back(entry);
    dims_.push_back(d);
    recompute_offsets();
  }

  // Landmark entries [first_new, end) are submap k's, in world; the rest of the landmarks are older.
  std::size_t associate(std::size_t first_new, std::size_t k, const SubmapSlamOptions& options,
                        std::vector<LoopClosure>& loops) {
    std::vector<std::size_t> news, olds;
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      if (entries_[e].is_base) continue;
      (e >= first_new ? news : olds).push_back(e);
    }
    if (news.empty() || olds.empty()) return 0;
    const double r2 = fusion_sigma_m_ * fusion_sigma_m_;
    auto block = [&](std::size_t a, std::size_t c) { return P_.block<3, 3>(offset(a), offset(c)); };
    // nu = L_new - L_old;  Cov(nu_a, nu_b) = P_nn' - P_no' - P_on' + P_oo' (+ r2 I on the same new one).
    struct Pair {
      std::size_t obs, nw, old;
    };
    std::vector<Pair> pairs;
    JcbbProblem problem;
    problem.observations = news.size();
    const double gate = core::chi_square_quantile(options.map_association.individual_probability, 3);
    for (std::size_t i = 0; i < news.size(); ++i) {
      for (std::size_t o : olds) {
        const Eigen::Vector3d nu = x_.segment<3>(offset(news[i])) - x_.segment<3>(offset(o));
        const Eigen::Matrix3d S = block(news[i], news[i]) - block(news[i], o) - block(o, news[i]) +
                                  block(o, o) + r2 * Eigen::Matrix3d::Identity();
        const Eigen::LLT<Eigen::Matrix3d> llt(S);
        if (llt.info() == Eigen::Success && nu.dot(llt.solve(nu)) < gate) {
          pairs.push_back({i, news[i], o});
          problem.candidates.push_back({i, o, nu});
        }
      }
    }
    if (pairs.empty()) return 0;
    const auto K = static_cast<Eigen::Index>(pairs.size());
    problem.innovation_covariance.resize(3 * K, 3 * K);
    for (Eigen::Index a = 0; a < K; ++a) {
      for (Eigen::Index c = 0; c < K; ++c) {
        const Pair& p = pairs[a];
        const Pair& q = pairs[c];
        Eigen::Matrix3d S = block(p.nw, q.nw) - block(p.nw, q.old) - block(p.old, q.nw) + block(p.old, q.old);
        if (p.nw == q.nw) S += r2 * Eigen::Matrix3d::Identity();
        problem.innovation_covariance.block<3, 3>(3 * a, 3 * c) = S;
      }
    }
    const JcbbResult chosen = jcbb(problem, options.map_association);

    // Older submaps that could overlap: the loop candidates, with their jointly compatible pairings.
    std::map<std::size_t, std::size_t> pairings_by_submap;
    for (const Pair& p : pairs) {
      const std::size_t s = entries_[p.old].landmark.last_submap;
      if (s + 1 < k) pairings_by_submap.emplace(s, 0);
    }
    for (const auto& c : chosen.pairing) {
      if (!c) continue;
      const std::size_t s = entries_[pairs[*c].old].landmark.last_submap;
      if (s + 1 < k) ++pairings_by_submap[s];
    }
    std::set<std::size_t> fused_submaps;
    for (const auto& [s, count] : pairings_by_submap) {
      const bool fused = count >= options.min_shared;
      loops.push_back({s, k, count, fused});
      if (fused) fused_submaps.insert(s);
    }
    std::vector<Pair> imposed;
    for (const auto& c : chosen.pairing) {
      if (!c) continue;
      const Pair& p = pairs[*c];
      const std::size_t s = entries_[p.old].landmark.last_submap;
      if (s + 1 >= k || fused_submaps.count(s)) imposed.push_back(p);
    }
    if (imposed.empty()) return 0;
    impose(imposed);
    return imposed.size();
  }

  // The constraints L_new - L_old = 0 in one EKF update, then the new copies are removed.
  template <typename Pairs>
  void impose(const Pairs& imposed) {
    const Eigen::Index n = x_.size();
    const auto m = static_cast<Eigen::Index>(imposed.size());
    Eigen::VectorXd nu(3 * m);
    Eigen::MatrixXd PHt(n, 3 * m);
    for (Eigen::Index a = 0; a < m; ++a) {
      const auto& p = imposed[a];
      nu.segment<3>(3 * a) = x_.segment<3>(offset(p.old)) - x_.segment<3>(offset(p.nw));  // z - h, z = 0
      PHt.middleCols(3 * a, 3) = P_.middleCols(offset(p.nw), 3) - P_.middleCols(offset(p.old), 3);
    }
    Eigen::MatrixXd S(3 * m, 3 * m);
    for (Eigen::Index a = 0; a < m; ++a) {
      const auto& p = imposed[a];
      S.middleRows(3 * a, 3) = PHt.middleRows(offset(p.nw), 3) - PHt.middleRows(offset(p.old), 3);
    }
    S += fusion_sigma_m_ * fusion_sigma_m_ * Eigen::MatrixXd::Identity(3 * m, 3 * m);
    S = 0.5 * (S + S.transpose()).eval();
    const Eigen::LLT<Eigen::MatrixXd> llt(S);
    const Eigen::MatrixXd Kt = llt.solve(PHt.transpose());  // S^-1 H P
    x_ += PHt * llt.solve(nu);
    P_ -= PHt * Kt;
    P_ = 0.5 * (P_ + P_.transpose()).eval();
    for (std::size_t e = 0; e < entries_.size(); ++e) {
      if (entries_[e].is_base) {
        const Eigen::Index o = offset(e);
        x_(o + 3) = geo::wrap_pi(x_(o + 3));
      }
    }
    std::vector<std::size_t> remove;
    for (const auto& p : imposed) {
      // The submap's local landmark now lives in the older entry.
      for (auto& ids : local_ids_)
        std::replace(ids.begin(), ids.end(), entries_[p.nw].id, entries_[p.old].id);
      auto& old = entries_[p.old].landmark;
      const auto& nw = entries_[p.nw].landmark;
      old.observations += nw.observations;
      old.last_submap = std::max(old.last_submap, nw.last_submap);
      remove.push_back(p.nw);
    }
    std::sort(remove.rbegin(), remove.rend());
    for (std::size_t e : remove) erase(e);
  }

  void erase(std::size_t e) {
    const Eigen::Index o = offset(e), d = dims_[e], n = x_.size();
    const Eigen::Index tail = n - o - d;
    x_.segment(o, tail) = x_.tail(tail).eval();
    x_.conservativeResize(n - d);
    P_.block(o, 0, tail, n) = P_.bottomRows(tail).eval();
    P_.block(0, o, n, tail) = P_.rightCols(tail).eval();
    P_.conservativeResize(n - d, n - d);
    entries_.erase(entries_.begin() + static_cast<std::ptrdiff_t>(e));
    dims_.erase(dims_.begin() + static_cast<std::ptrdiff_t>(e));
    for (auto& be : base_entries_) {
      if (be > e) --be;
    }
    recompute_offsets();
  }

  double fusion_sigma_m_;
  Eigen::VectorXd x_;
  Eigen::MatrixXd P_;
  std::vector<Entry> entries_;
  std::vector<Eigen::Index> dims_;
  std::vector<Eigen::Index> offsets_;
  std::vector<std::size_t> base_entries_;            // entry index of base k
  std::vector<std::vector<std::size_t>> local_ids_;  // per submap: the map entry id of each local landmark
  std::size_t next_id_ = 0;
};

struct Attitude {
  double roll = 0, pitch = 0, yaw = 0;
};

Attitude attitude_rpy_at(const std::vector<posegraph::AttitudeSample>& attitude, std::uint64_t t) {
  const geo::RollPitchYaw a = geo::roll_pitch_yaw(posegraph::attitude_at(attitude, t));
  return {a.roll_rad, a.pitch_rad, a.yaw_rad};
}

struct DepthReading {
  double depth_m;
  double sigma_m;
};

// Linear interpolation between the bracketing depth samples when the nearer is within max_offset_s;
// the nearest sample within max_offset_s outside their span.
std::optional<DepthReading> depth_at(const std::vector<posegraph::DepthSample>& depth, std::uint64_t t,
                                     double max_offset_s) {
  if (depth.empty()) return std::nullopt;
  const auto max_ns = static_cast<std::uint64_t>(max_offset_s * 1e9);
  auto it = std::lower_bound(depth.begin(), depth.end(), t,
                             [](const posegraph::DepthSample& d, std::uint64_t s) { return d.stamp_ns < s; });
  if (it == depth.end()) {
    const auto& last = depth.back();
    if (t - last.stamp_ns <= max_ns) return DepthReading{last.depth_m, last.sigma_m};
    return std::nullopt;
  }
  if (it->stamp_ns == t || it == depth.begin()) {
    if (it->stamp_ns - t <= max_ns) return DepthReading{it->depth_m, it->sigma_m};
    return std::nullopt;
  }
  const auto& hi = *it;
  const auto& lo = *(it - 1);
  if (std::min(t - lo.stamp_ns, hi.stamp_ns - t) > max_ns) return std::nullopt;
  const double f = static_cast<double>(t - lo.stamp_ns) / static_cast<double>(hi.stamp_ns - lo.stamp_ns);
  return DepthReading{lo.depth_m + f * (hi.depth_m - lo.depth_m), std::max(lo.sigma_m, hi.sigma_m)};
}

void check_sightings(const std::vector<LandmarkSighting>& sightings) {
  for (std::size_t i = 0; i < sightings.size(); ++i) {
    const auto& s = sightings[i];
    if (!s.p_body_m.allFinite()) {
      throw core::InputError("mission", std::nullopt,
                             "submap: sighting " + std::to_string(i) + " has a non-finite position", i);
    }
    const Eigen::Matrix3d C = 0.5 * (s.covariance + s.covariance.transpose());
    const Eigen::LLT<Eigen::Matrix3d> llt(C);
    if (!s.covariance.allFinite() || llt.info() != Eigen::Success) {
      throw core::InputError(
          "mission", std::nullopt,
          "submap: sighting " + std::to_string(i) + " has a covariance that is not positive definite", i);
    }
  }
}

}  // namespace

SubmapSlamResult run_submap_slam(const posegraph::MissionInputs& inputs_in,
                                 const std::vector<LandmarkSighting>& sightings_in,
                                 const SubmapSlamOptions& options) {
  if (auto e = options.check()) throw core::UsageError(*e);
  check_sightings(sightings_in);
  posegraph::MissionInputs inputs = inputs_in;
  auto by_stamp = [](const auto& a, const auto& b) { return a.stamp_ns < b.stamp_ns; };
  std::stable_sort(inputs.dvl.begin(), inputs.dvl.end(), by_stamp);
  std::stable_sort(inputs.attitude.begin(), inputs.attitude.end(), by_stamp);
  std::stable_sort(inputs.depth.begin(), inputs.depth.end(), by_stamp);
  std::stable_sort(inputs.fixes.begin(), inputs.fixes.end(), by_stamp);
  std::vector<LandmarkSighting> sightings = sightings_in;
  std::stable_sort(sightings.begin(), sightings.end(), by_stamp);

  SubmapSlamResult result;
  std::vector<const posegraph::DvlSample*> dvl;
  for (const auto& d : inputs.dvl) {
    if (d.valid && d.v_body_mps.allFinite()) {
      dvl.push_back(&d);
    } else {
      ++result.dvl_invalid;
    }
  }
  if (dvl.empty()) throw core::InputError("mission", std::nullopt, "submap: no valid DVL sample");
  if (inputs.attitude.empty()) throw core::InputError("mission", std::nullopt, "submap: no attitude sample");

  const std::uint64_t t0 = dvl.front()->stamp_ns;
  const Attitude a0 = attitude_rpy_at(inputs.attitude, t0);
  Eigen::Vector2d start_xy = Eigen::Vector2d::Zero();
  if (options.start_position_m) {
    start_xy = *options.start_position_m;
  } else if (!inputs.fixes.empty()) {
    start_xy = inputs.fixes.front().p_world_m.head<2>();
  }
  double start_depth = 0.0;
  if (auto d = depth_at(inputs.depth, t0, options.depth_max_time_offset_s)) {
    start_depth = d->depth_m;
  } else if (!inputs.depth.empty()) {
    start_depth = inputs.depth.front().depth_m;
  }

  GlobalMap map(options.fusion_sigma_m);
  map.add_first_base(Eigen::Vector4d(start_xy.x(), start_xy.y(), start_depth, a0.yaw));
  // Joined submaps, kept (with their smoother logs) for the backward passes after the last loop closure.
  std::vector<std::unique_ptr<EkfSubmap>> finished;

  auto sub = std::make_unique<EkfSubmap>(t0, start_depth, options.ekf);
  double last_yaw = a0.yaw;
  sub->record_pose(a0.roll, a0.pitch);

  auto predict_to = [&](std::uint64_t t, const posegraph::DvlSample& d) {
    const Attitude a = attitude_rpy_at(inputs.attitude, t);
    sub->predict(t, d.v_body_mps, d.sigma_mps, a.roll, a.pitch, geo::angle_diff(a.yaw, last_yaw));
    last_yaw = a.yaw;
    return a;
  };
  auto end_submap = [&](const std::string& reason) {
    SubmapSummary summary;
    summary.start_stamp_ns = sub->start_stamp();
    summary.end_stamp_ns = sub->stamp();
    summary.end_position_sigma_m = sub->position_sigma_m();
    summary.tentative_dropped = sub->drop_tentative();
    summary.landmarks = sub->landmark_count();
    summary.end_reason = reason;
    const std::size_t k = result.submaps.size();
    result.map_associations += map.join(*sub, k, options, result.loop_candidates);
    result.submaps.push_back(summary);
    // The next base's depth: the sensor's reading there (also imposed on the base in the map), else
    // the filtered depth.
    double depth_now = sub->start_depth_m() + sub->state()(2);
    if (auto reading = depth_at(inputs.depth, sub->stamp(), options.depth_max_time_offset_s);
        reading && options.ekf.use_depth) {
      depth_now = reading->depth_m;
      map.update_base_depth(k + 1, reading->depth_m,
                            reading->sigma_m > 0.0 ? reading->sigma_m : options.ekf.depth_sigma_m);
    }
    const std::uint64_t stamp_now = sub->stamp();
    finished.push_back(std::move(sub));
    sub = std::make_unique<EkfSubmap>(stamp_now, depth_now, options.ekf);
  };
  std::size_t si = 0;
  while (si < sightings.size() && sightings[si].stamp_ns < t0) {
    ++result.sightings_outside_dvl;
    ++si;
  }
  // One ping's sightings (equal stamps) at the state's stamp.
  auto process_batch = [&](const Attitude& a) {
    std::vector<LandmarkSighting> batch;
    const std::uint64_t t = sightings[si].stamp_ns;
    while (si < sightings.size() && sightings[si].stamp_ns == t) batch.push_back(sightings[si++]);
    const ObserveStats stats = sub->observe(batch, a.roll, a.pitch);
    result.local_associations += stats.associated;
    result.sightings_used += batch.size();
    if (sub->confirmed_count() >= options.ekf.max_landmarks) end_submap("landmarks");
  };

  for (std::size_t k = 1; k < dvl.size(); ++k) {
    const posegraph::DvlSample& d = *dvl[k];
    while (si < sightings.size() && sightings[si].stamp_ns < d.stamp_ns) {
      process_batch(predict_to(sightings[si].stamp_ns, d));
    }
    const Attitude a = predict_to(d.stamp_ns, d);
    if (options.ekf.use_depth) {
      if (auto depth = depth_at(inputs.depth, d.stamp_ns, options.depth_max_time_offset_s)) {
        sub->update_depth(depth->depth_m, depth->sigma_m);
      }
    }
    sub->record_pose(a.roll, a.pitch);
    while (si < sightings.size() && sightings[si].stamp_ns == d.stamp_ns) process_batch(a);
    if (sub->position_sigma_m() > options.ekf.max_position_sigma_m) end_submap("uncertainty");
  }
  result.sightings_outside_dvl += sightings.size() - si;
  if (sub->history().empty() && sub->landmark_count() == 0 && !finished.empty()) {
    // The last submap started at the final DVL sample and saw nothing: nothing to join.
  } else {
    end_submap("end of data");
  }

  // World poses: T_world_body = B_k (+) the smoothed (and the filtered) pose in submap k.
  for (std::size_t k = 0; k < finished.size(); ++k) {
    const EkfSubmap& sm = *finished[k];
    std::vector<SubmapPose> smoothed;
    if (!options.ekf.smooth) {
      smoothed = sm.history();
    } else if (options.smooth_from_map) {
      const auto [x_final, P_final] = map.local_state(k);
      smoothed = sm.smoothed_history(x_final, P_final);
    } else {
      smoothed = sm.smoothed_history();
    }
    const Eigen::Vector4d b = map.base(k);
    const Eigen::Matrix4d Pb = map.base_covariance(k);
    const Eigen::Matrix3d Rb = rot_z(b(3));
    auto in_world = [&](const SubmapPose& pose) {
      const Eigen::Vector3d p = b.head<3>() + Rb * pose.x_base.head<3>();
      const double yaw = geo::wrap_pi(b(3) + pose.x_base(3));
      return std::make_pair(pose.stamp_ns,
                            geo::Pose3{geo::from_roll_pitch_yaw(pose.roll_rad, pose.pitch_rad, yaw), p});
    };
    for (const SubmapPose& pose : sm.history()) result.filtered_trajectory.push_back(in_world(pose));
    for (const SubmapPose& pose : smoothed) {
      result.trajectory.push_back(in_world(pose));
      Eigen::Matrix<double, 3, 4> Fb = Eigen::Matrix<double, 3, 4>::Zero();
      Fb.leftCols<3>().setIdentity();
      Fb.col(3) = rot_z_derivative(b(3)) * pose.x_base.head<3>();
      result.trajectory_position_covariance.push_back(
          Fb * Pb * Fb.transpose() + Rb * pose.covariance.topLeftCorner<3, 3>() * Rb.transpose());
    }
  }
  result.landmarks = map.landmarks();
  result.loop_closures_fused =
      static_cast<std::size_t>(std::count_if(result.loop_candidates.begin(), result.loop_candidates.end(),
                                             [](const LoopClosure& l) { return l.fused; }));
  return result;
}

}  // namespace auvkit::submap
