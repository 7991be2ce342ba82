#include "submap/ekf_submap.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"
#include "geo/rotation.h"

namespace auvkit::submap {

namespace {
constexpr Eigen::Index kVehicle = 4;  // t_x, t_y, t_z, yaw

std::string fmt(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

Eigen::Index landmark_offset(std::size_t j) { return kVehicle + 3 * static_cast<Eigen::Index>(j); }
}  // namespace

std::optional<std::string> EkfSubmapOptions::check() const {
  if (!(dvl_sigma_mps > 0.0)) return "submap.dvl_sigma_mps = " + fmt(dvl_sigma_mps) + ", must be > 0";
  if (!(heading_random_walk_rad_per_sqrt_s >= 0.0)) {
    return "submap.heading_random_walk_rad_per_sqrt_s = " + fmt(heading_random_walk_rad_per_sqrt_s) +
           ", must be >= 0";
  }
  if (!(depth_sigma_m > 0.0)) return "submap.depth_sigma_m = " + fmt(depth_sigma_m) + ", must be > 0";
  if (max_landmarks < 1) return "submap.max_landmarks = 0, must be >= 1";
  if (!(max_position_sigma_m > 0.0)) {
    return "submap.max_position_sigma_m = " + fmt(max_position_sigma_m) + ", must be > 0";
  }
  if (min_observations < 1) return "submap.min_observations = 0, must be >= 1";
  if (!(tentative_timeout_s > 0.0)) {
    return "submap.tentative_timeout_s = " + fmt(tentative_timeout_s) + ", must be > 0";
  }
  if (auto e = association.check()) return "submap.association: " + *e;
  return std::nullopt;
}

Eigen::Matrix3d rot_z(double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  return R;
}

Eigen::Matrix3d rot_z_derivative(double yaw_rad) {
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);
  Eigen::Matrix3d D;
  D << -s, -c, 0, c, -s, 0, 0, 0, 0;
  return D;
}

Eigen::Matrix3d rot_roll_pitch(double roll_rad, double pitch_rad) {
  return geo::from_roll_pitch_yaw(roll_rad, pitch_rad, 0.0).toRotationMatrix();
}

EkfSubmap::EkfSubmap(std::uint64_t start_stamp_ns, double start_depth_m, const EkfSubmapOptions& options)
    : options_(options),
      start_stamp_ns_(start_stamp_ns),
      stamp_ns_(start_stamp_ns),
      start_depth_m_(start_depth_m),
      x_(Eigen::VectorXd::Zero(kVehicle)),
      P_(Eigen::MatrixXd::Zero(kVehicle, kVehicle)) {
  if (auto e = options_.check()) throw core::UsageError(*e);
}

void EkfSubmap::predict(std::uint64_t stamp_ns, const Eigen::Vector3d& v_body_mps, double sigma_mps,
                        double roll_rad, double pitch_rad, double delta_heading_rad) {
  if (stamp_ns < stamp_ns_) {
    throw core::UsageError("submap: predict to " + std::to_string(stamp_ns) + " ns before the state's " +
                           std::to_string(stamp_ns_) + " ns");
  }
  const double dt = 1e-9 * static_cast<double>(stamp_ns - stamp_ns_);
  stamp_ns_ = stamp_ns;
  if (dt == 0.0 && delta_heading_rad == 0.0) return;
  const double sigma = sigma_mps > 0.0 ? sigma_mps : options_.dvl_sigma_mps;
  // The velocity is rotated with the heading half-way through the interval.
  const double yaw_mid = x_(3) + 0.5 * delta_heading_rad;
  const Eigen::VectorXd x_filtered = options_.smooth ? x_ : Eigen::VectorXd();
  const Eigen::Matrix3d R_rp = rot_roll_pitch(roll_rad, pitch_rad);
  const Eigen::Vector3d v_level = R_rp * v_body_mps;
  x_.head<3>() += rot_z(yaw_mid) * v_level * dt;
  x_(3) = geo::wrap_pi(x_(3) + delta_heading_rad);

  // F = I except d t / d yaw; only the vehicle rows and columns change.
  Eigen::Matrix4d F = Eigen::Matrix4d::Identity();
  F.block<3, 1>(0, 3) = rot_z_derivative(yaw_mid) * v_level * dt;
  LogEntry entry;
  Eigen::MatrixXd FPv;  // F P_k|k^{:,v}: n x 4, for the smoother gain
  if (options_.smooth) {
    entry.kind = LogEntry::Kind::kPredict;
    entry.x = x_filtered;
    entry.cov_vv = P_.topLeftCorner<4, 4>();
    FPv = P_.leftCols(kVehicle);
    FPv.topRows(kVehicle) = (F * FPv.topRows(kVehicle)).eval();
  }
  P_.topRows(kVehicle) = (F * P_.topRows(kVehicle)).eval();
  P_.leftCols(kVehicle) = (P_.leftCols(kVehicle) * F.transpose()).eval();
  // Q: the velocity noise integrated over dt (white per DVL sample, so sigma dt), and the heading walk.
  const Eigen::Matrix3d G = rot_z(yaw_mid) * R_rp * dt;
  P_.topLeftCorner<3, 3>() += sigma * sigma * G * G.transpose();
  const double q = options_.heading_random_walk_rad_per_sqrt_s;
  P_(3, 3) += q * q * dt;
  if (options_.smooth) {
    // RTS gain, vehicle rows: C_v^T = P_k+1|k^-1 F P_k|k^{:,v}. Its landmark rows are [0 I] (static
    // landmarks, no process noise on them), so only these 4 rows need keeping. LDLT copes with the
    // semi-definite P at a submap's start (zero pivots solve to zero).
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(P_);
    const Eigen::MatrixXd Ct = ldlt.solve(FPv);
    entry.x_predicted_v = x_.head<4>();
    entry.gain = Ct.transpose();
    // C_v P_k+1|k C_v^T = C_v F P_k|k^{:,v}.
    const Eigen::Matrix4d G = entry.gain * FPv;
    entry.gain_cov = 0.5 * (G + G.transpose());
    log_.push_back(std::move(entry));
  }
}

void EkfSubmap::update_depth(double depth_m, double sigma_m) {
  const double sigma = sigma_m > 0.0 ? sigma_m : options_.depth_sigma_m;
  // h = t_z, H = e_z: the scalar Kalman update.
  const double innovation = (depth_m - start_depth_m_) - x_(2);
  const double S = P_(2, 2) + sigma * sigma;
  const Eigen::VectorXd K = P_.col(2) / S;
  x_ += K * innovation;
  x_(3) = geo::wrap_pi(x_(3));
  P_ -= K * P_.row(2);
  P_ = 0.5 * (P_ + P_.transpose()).eval();
}

std::size_t EkfSubmap::confirmed_count() const {
  return static_cast<std::size_t>(
      std::count_if(landmarks_.begin(), landmarks_.end(),
                    [&](const SubmapLandmark& l) { return l.observations >= options_.min_observations; }));
}

double EkfSubmap::position_sigma_m() const {
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(P_.topLeftCorner<2, 2>());
  return std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
}

void EkfSubmap::record_pose(double roll_rad, double pitch_rad) {
  history_.push_back({stamp_ns_, x_.head<4>(), P_.topLeftCorner<4, 4>(), roll_rad, pitch_rad});
  if (options_.smooth) {
    LogEntry e;
    e.kind = LogEntry::Kind::kPose;
    e.pose = history_.size() - 1;
    log_.push_back(std::move(e));
  }
}

void EkfSubmap::remove_landmark(std::size_t j) {
  const Eigen::Index o = landmark_offset(j);
  const Eigen::Index n = x_.size();
  const Eigen::Index tail = n - o - 3;
  if (options_.smooth) {
    // Dropping L_j marginalises it. Later data see only the rest R, so the smoothed L_j follows from the
    // smoothed R by the conditional: L_j = x_j + B (R - x_R), B = P_jR P_R^-1.
    LogEntry e;
    e.kind = LogEntry::Kind::kRemoveLandmark;
    e.offset = o;
    e.x = x_.segment<3>(o);
    e.x_rest.resize(n - 3);
    e.x_rest << x_.head(o), x_.tail(tail);
    Eigen::MatrixXd P_R(n - 3, n - 3), P_Rj(n - 3, 3);
    P_R << P_.topLeftCorner(o, o), P_.topRightCorner(o, tail), P_.bottomLeftCorner(tail, o),
        P_.bottomRightCorner(tail, tail);
    P_Rj << P_.block(0, o, o, 3), P_.block(o + 3, o, tail, 3);
    e.gain = Eigen::LDLT<Eigen::MatrixXd>(P_R).solve(P_Rj).transpose();
    e.cov_vv.topLeftCorner<3, 3>() = P_.block<3, 3>(o, o) - e.gain * P_Rj;
    log_.push_back(std::move(e));
  }
  x_.segment(o, tail) = x_.tail(tail).eval();
  x_.conservativeResize(n - 3);
  P_.block(o, 0, tail, n) = P_.bottomRows(tail).eval();
  P_.block(0, o, n, tail) = P_.rightCols(tail).eval();
  P_.conservativeResize(n - 3, n - 3);
  landmarks_.erase(landmarks_.begin() + static_cast<std::ptrdiff_t>(j));
}

void EkfSubmap::add_landmark(const posegraph::LandmarkSighting& s, const Eigen::Matrix3d& R_rp) {
  // L = t + Rz(yaw) R_rp p_body;  dL/dt = I, dL/dyaw = Rz'(yaw) R_rp p_body, dL/dp_body = Rz R_rp.
  const Eigen::Vector3d p_level = R_rp * s.p_body_m;
  const Eigen::Vector3d L = x_.head<3>() + rot_z(x_(3)) * p_level;
  Eigen::Matrix<double, 3, 4> Jv;
  Jv.leftCols<3>().setIdentity();
  Jv.col(3) = rot_z_derivative(x_(3)) * p_level;
  const Eigen::Matrix3d Jz = rot_z(x_(3)) * R_rp;

  const Eigen::Index n = x_.size();
  x_.conservativeResize(n + 3);
  x_.tail<3>() = L;
  const Eigen::MatrixXd cross = Jv * P_.topRows(kVehicle);  // 3 x n
  P_.conservativeResize(n + 3, n + 3);
  P_.block(n, 0, 3, n) = cross;
  P_.block(0, n, n, 3) = cross.transpose();
  P_.block<3, 3>(n, n) = Jv * P_.topLeftCorner<4, 4>() * Jv.transpose() + Jz * s.covariance * Jz.transpose();
  landmarks_.push_back({1, s.stamp_ns, s.stamp_ns});
  if (options_.smooth) {
    LogEntry e;
    e.kind = LogEntry::Kind::kAddLandmark;
    log_.push_back(std::move(e));
  }
}

void EkfSubmap::drop_timed_out() {
  if (!std::isfinite(options_.tentative_timeout_s)) return;  // kept until the submap ends
  const auto timeout_ns = static_cast<std::uint64_t>(options_.tentative_timeout_s * 1e9);
  for (std::size_t j = landmarks_.size(); j-- > 0;) {
    const auto& l = landmarks_[j];
    if (l.observations < options_.min_observations && stamp_ns_ > l.first_stamp_ns + timeout_ns) {
      remove_landmark(j);
    }
  }
}

std::size_t EkfSubmap::drop_tentative() {
  std::size_t dropped = 0;
  for (std::size_t j = landmarks_.size(); j-- > 0;) {
    if (landmarks_[j].observations < options_.min_observations) {
      remove_landmark(j);
      ++dropped;
    }
  }
  return dropped;
}

std::vector<SubmapPose> EkfSubmap::smoothed_history() const { return smoothed_history(x_, P_); }

std::vector<SubmapPose> EkfSubmap::smoothed_history(const Eigen::VectorXd& x_final,
                                                    const Eigen::MatrixXd& P_final) const {
  if (!options_.smooth) throw core::UsageError("submap: smoothed_history() needs options.smooth = true");
  if (x_final.size() != x_.size() || P_final.rows() != x_.size() || P_final.cols() != x_.size()) {
    throw core::UsageError("submap: smoothed_history() from a final state of size " +
                           std::to_string(x_final.size()) + " (covariance " + std::to_string(P_final.rows()) +
                           " x " + std::to_string(P_final.cols()) + "), the submap's state has " +
                           std::to_string(x_.size()));
  }
  // Backward over the log from the current (final) state, the smoothed state being over the state's
  // layout at each point of the forward pass. Landmarks are static, so their smoothed means and their
  // covariance among themselves change only where a landmark was added or removed; the vehicle's are
  // the RTS recursion
  //   x^v_k|N = x^v_k|k + C_v (x_k+1|N - x_k+1|k)
  //   P^vv_k|N = P^vv_k|k + C_v P_k+1|N C_v^T - C_v P_k+1|k C_v^T,   P^vL_k|N = C_v P_k+1|N^{:,L}
  // (the full-state RTS with C's landmark rows [0 I]).
  std::vector<SubmapPose> out = history_;
  Eigen::VectorXd xs = x_final;
  Eigen::MatrixXd Ps = P_final;
  for (auto it = log_.rbegin(); it != log_.rend(); ++it) {
    const LogEntry& e = *it;
    const Eigen::Index n = xs.size();
    switch (e.kind) {
      case LogEntry::Kind::kPose: {
        SubmapPose& p = out[e.pose];
        p.x_base = xs.head<4>();
        p.covariance = 0.5 * (Ps.topLeftCorner<4, 4>() + Ps.topLeftCorner<4, 4>().transpose());
        break;
      }
      case LogEntry::Kind::kAddLandmark:
        // Appended last: before it, the smoothed state is the marginal without it.
        xs.conservativeResize(n - 3);
        Ps.conservativeResize(n - 3, n - 3);
        break;
      case LogEntry::Kind::kRemoveLandmark: {
        Eigen::VectorXd d = xs - e.x_rest;
        d(3) = geo::angle_diff(xs(3), e.x_rest(3));
        const Eigen::Vector3d xj = e.x + e.gain * d;
        const Eigen::MatrixXd PjR = e.gain * Ps;  // 3 x n
        const Eigen::Matrix3d Pjj = e.cov_vv.topLeftCorner<3, 3>() + PjR * e.gain.transpose();
        const Eigen::Index o = e.offset, tail = n - o;
        Eigen::VectorXd x2(n + 3);
        x2 << xs.head(o), xj, xs.tail(tail);
        Eigen::MatrixXd P2(n + 3, n + 3);
        P2.topLeftCorner(o, o) = Ps.topLeftCorner(o, o);
        P2.topRightCorner(o, tail) = Ps.topRightCorner(o, tail);
        P2.bottomLeftCorner(tail, o) = Ps.bottomLeftCorner(tail, o);
        P2.bottomRightCorner(tail, tail) = Ps.bottomRightCorner(tail, tail);
        P2.block(o, 0, 3, o) = PjR.leftCols(o);
        P2.block(o, o + 3, 3, tail) = PjR.rightCols(tail);
        P2.block(0, o, o, 3) = PjR.leftCols(o).transpose();
        P2.block(o + 3, o, tail, 3) = PjR.rightCols(tail).transpose();
        P2.block<3, 3>(o, o) = 0.5 * (Pjj + Pjj.transpose());
        xs = std::move(x2);
        Ps = std::move(P2);
        break;
      }
      case LogEntry::Kind::kPredict: {
        // x_k+1|N - x_k+1|k: the landmarks' part against x_k|k's (prediction leaves them).
        Eigen::VectorXd d = xs - e.x;
        d.head<4>() = xs.head<4>() - e.x_predicted_v;
        d(3) = geo::angle_diff(xs(3), e.x_predicted_v(3));
        const Eigen::MatrixXd M = e.gain * Ps;  // C_v P_k+1|N, 4 x n
        xs.head<4>() = e.x.head<4>() + e.gain * d;
        xs(3) = geo::wrap_pi(xs(3));
        Eigen::Matrix4d Pvv = e.cov_vv + M * e.gain.transpose() - e.gain_cov;
        Ps.topLeftCorner<4, 4>() = 0.5 * (Pvv + Pvv.transpose());
        Ps.topRightCorner(4, n - 4) = M.rightCols(n - 4);
        Ps.bottomLeftCorner(n - 4, 4) = M.rightCols(n - 4).transpose();
        break;
      }
    }
  }
  return out;
}

ObserveStats EkfSubmap::observe(const std::vector<posegraph::LandmarkSighting>& batch, double roll_rad,
                                double pitch_rad) {
  ObserveStats stats;
  if (batch.empty()) return stats;
  const Eigen::Matrix3d R_rp = rot_roll_pitch(roll_rad, pitch_rad);
  const Eigen::Vector3d t = x_.head<3>();
  const double yaw = x_(3);
  // h_j = R^T (L_j - t) with R = Rz(yaw) R_rp:  dh/dt = -R^T, dh/dyaw = R_rp^T Rz'^T (L_j - t),
  // dh/dL_j = R^T.
  const Eigen::Matrix3d R = rot_z(yaw) * R_rp;
  const Eigen::Matrix3d Rt = R.transpose();
  const Eigen::Matrix3d dRt_dyaw = R_rp.transpose() * rot_z_derivative(yaw).transpose();

  struct Pairing {
    std::size_t obs, lm;
    Eigen::Vector3d nu;
    Eigen::Matrix<double, 3, 4> Hv;
  };
  std::vector<Pairing> pairs;
  const double gate = core::chi_square_quantile(options_.association.individual_probability, 3);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    for (std::size_t j = 0; j < landmarks_.size(); ++j) {
      const Eigen::Vector3d d = x_.segment<3>(landmark_offset(j)) - t;
      Pairing p{i, j, batch[i].p_body_m - Rt * d, {}};
      p.Hv.leftCols<3>() = -Rt;
      p.Hv.col(3) = dRt_dyaw * d;
      // S = H P H^T + R for this pairing alone: the individual gate before the joint search.
      const Eigen::Index o = landmark_offset(j);
      const Eigen::Matrix3d S =
          p.Hv * P_.topLeftCorner<4, 4>() * p.Hv.transpose() + p.Hv * P_.block(0, o, 4, 3) * R +
          Rt * P_.block(o, 0, 3, 4) * p.Hv.transpose() + Rt * P_.block<3, 3>(o, o) * R + batch[i].covariance;
      const Eigen::LLT<Eigen::Matrix3d> llt(S);
      if (llt.info() == Eigen::Success && p.nu.dot(llt.solve(p.nu)) < gate) pairs.push_back(std::move(p));
    }
  }

  std::vector<bool> paired(batch.size(), false);
  if (!pairs.empty()) {
    const Eigen::Index n = x_.size();
    const auto K = static_cast<Eigen::Index>(pairs.size());
    // Rows of the stacked Jacobian, dense over the state (n is small in a submap).
    Eigen::MatrixXd H = Eigen::MatrixXd::Zero(3 * K, n);
    for (Eigen::Index k = 0; k < K; ++k) {
      H.block(3 * k, 0, 3, 4) = pairs[k].Hv;
      H.block(3 * k, landmark_offset(pairs[k].lm), 3, 3) = Rt;
    }
    Eigen::MatrixXd S = H * P_ * H.transpose();
    JcbbProblem problem;
    problem.observations = batch.size();
    for (Eigen::Index k = 0; k < K; ++k) {
      for (Eigen::Index l = 0; l < K; ++l) {
        if (pairs[k].obs == pairs[l].obs) S.block<3, 3>(3 * k, 3 * l) += batch[pairs[k].obs].covariance;
      }
      problem.candidates.push_back({pairs[k].obs, pairs[k].lm, pairs[k].nu});
    }
    problem.innovation_covariance = S;
    JcbbResult chosen = options_.use_jcbb ? jcbb(problem, options_.association)
                                          : nearest_neighbour(problem, options_.association);
    if (!options_.use_jcbb) {
      // A landmark takes one sighting per update: later claimants of the same one stay unpaired.
      std::vector<std::size_t> taken;
      for (auto& c : chosen.pairing) {
        if (!c) continue;
        const std::size_t lm = problem.candidates[*c].feature;
        if (std::find(taken.begin(), taken.end(), lm) != taken.end()) {
          c.reset();
        } else {
          taken.push_back(lm);
        }
      }
    }

    std::vector<Eigen::Index> rows;
    for (const auto& c : chosen.pairing) {
      if (c) rows.push_back(static_cast<Eigen::Index>(*c));
    }
    if (!rows.empty()) {
      const auto m = static_cast<Eigen::Index>(rows.size());
      Eigen::MatrixXd Hs(3 * m, n);
      Eigen::VectorXd nu(3 * m);
      Eigen::MatrixXd Rs = Eigen::MatrixXd::Zero(3 * m, 3 * m);
      for (Eigen::Index a = 0; a < m; ++a) {
        const auto& p = pairs[rows[a]];
        Hs.middleRows(3 * a, 3) = H.middleRows(3 * rows[a], 3);
        nu.segment<3>(3 * a) = p.nu;
        Rs.block<3, 3>(3 * a, 3 * a) = batch[p.obs].covariance;
        paired[p.obs] = true;
        auto& lm = landmarks_[p.lm];
        ++lm.observations;
        lm.last_stamp_ns = stamp_ns_;
      }
      const Eigen::MatrixXd PHt = P_ * Hs.transpose();
      const Eigen::MatrixXd Sm = Hs * PHt + Rs;
      const Eigen::MatrixXd Kg = Sm.llt().solve(PHt.transpose()).transpose();
      x_ += Kg * nu;
      x_(3) = geo::wrap_pi(x_(3));
      // Joseph form keeps P symmetric positive semi-definite.
      const Eigen::MatrixXd IKH = Eigen::MatrixXd::Identity(n, n) - Kg * Hs;
      P_ = IKH * P_ * IKH.transpose() + Kg * Rs * Kg.transpose();
      stats.associated = static_cast<std::size_t>(m);
    }
  }
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (!paired[i]) {
      add_landmark(batch[i], R_rp);
      ++stats.added;
    }
  }
  drop_timed_out();
  return stats;
}

}  // namespace auvkit::submap
