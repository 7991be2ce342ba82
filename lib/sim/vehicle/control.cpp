#include "sim/vehicle/control.h"

#include <algorithm>
#include <cmath>

#include "geo/rotation.h"

namespace auvkit::sim {

ControlGains read_control_gains(Config& c) {
  ControlGains g;
  constexpr NumberRule kPositive{.min = 0.0, .min_exclusive = true};
  g.adaptive = c.boolean("adaptive", g.adaptive);
  g.observer_bandwidth_radps = c.number("observer_bandwidth_radps", g.observer_bandwidth_radps, kPositive);
  g.integral_bandwidth_radps = c.number("integral_bandwidth_radps", g.integral_bandwidth_radps, {.min = 0.0});
  std::vector<double> bw(g.bandwidth_radps.data(), g.bandwidth_radps.data() + 6);
  bw = c.numbers("bandwidth_radps", bw);
  if (bw.size() != 6) c.fail("bandwidth_radps", "must be 6 numbers [surge, sway, heave, roll, pitch, yaw]");
  for (int i = 0; i < 6; ++i) {
    if (bw[static_cast<std::size_t>(i)] < 0.0) c.fail("bandwidth_radps", "must be >= 0");
    g.bandwidth_radps[i] = bw[static_cast<std::size_t>(i)];
  }
  g.depth_gain_radps = c.number("depth_gain_radps", g.depth_gain_radps, kPositive);
  g.heading_gain_radps = c.number("heading_gain_radps", g.heading_gain_radps, kPositive);
  g.pitch_gain_radps = c.number("pitch_gain_radps", g.pitch_gain_radps, kPositive);
  g.position_gain_radps = c.number("position_gain_radps", g.position_gain_radps, kPositive);
  g.stop_gain_radps = c.number("stop_gain_radps", g.stop_gain_radps, kPositive);
  g.max_vertical_speed_mps = c.number("max_vertical_speed_mps", g.max_vertical_speed_mps, kPositive);
  g.max_yaw_rate_radps = c.number("max_yaw_rate_radps", g.max_yaw_rate_radps, kPositive);
  g.lookahead_m = c.number("lookahead_m", g.lookahead_m, kPositive);
  g.ilos_gain = c.number("ilos_gain", g.ilos_gain, {.min = 0.0});
  g.line_acceptance_m = c.number("line_acceptance_m", g.line_acceptance_m, kPositive);
  g.hover_acceptance_m = c.number("hover_acceptance_m", g.hover_acceptance_m, kPositive);
  c.finish();
  return g;
}

AdaptiveController::AdaptiveController(const HydroParams& nominal, const ControlGains& gains)
    : nominal_(nominal), gains_(gains) {
  M_rb_ = nominal.rigid_body_mass();
  M_a_ = Matrix6d(nominal.added_mass.asDiagonal());
  M_ = M_rb_ + M_a_;
  K_ = gains.bandwidth_radps.cwiseProduct(M_.diagonal());
}

Vector6d AdaptiveController::compute(const PlantState& x, const Vector6d& nu_ref, const std::array<bool, 6>& active,
                                     double dt_s) {
  const Vector6d& nu = x.nu;
  n_hat_ = coriolis_times(M_rb_, nu) + coriolis_times(M_a_, nu) + nominal_.damping_linear.cwiseProduct(nu) +
           nominal_.damping_quadratic.cwiseProduct(nu.cwiseAbs()).cwiseProduct(nu) +
           restoring(nominal_, x.p_m.z(), x.q);
  if (!started_) {
    momentum_integral_ = M_ * nu;  // d^ starts at 0
    started_ = true;
  }
  const Vector6d s = nu - nu_ref;
  Vector6d correction = Vector6d::Zero();
  if (gains_.adaptive) {
    d_hat_ = gains_.observer_bandwidth_radps * (M_ * nu - momentum_integral_);
    // Projection onto the box |d_i| <= d_max,i, with the integral moved to match (no wind-up).
    const Vector6d clamped = d_hat_.cwiseMax(-gains_.disturbance_limit).cwiseMin(gains_.disturbance_limit);
    if (clamped != d_hat_) {
      d_hat_ = clamped;
      momentum_integral_ = M_ * nu - d_hat_ / gains_.observer_bandwidth_radps;
    }
    correction = d_hat_;
  } else {
    for (int i = 0; i < 6; ++i)
      if (active[static_cast<std::size_t>(i)]) velocity_integral_[i] += s[i] * dt_s;
    const Vector6d Ki = gains_.integral_bandwidth_radps * K_;
    correction = Ki.cwiseProduct(velocity_integral_);  // tau = n^ - K s - K_i int(s)
    for (int i = 0; i < 6; ++i) {
      // Anti-windup: the integral term stays inside the same box as the observer's estimate.
      const double lim = gains_.disturbance_limit[i];
      if (std::abs(correction[i]) > lim && Ki[i] > 0.0) {
        correction[i] = std::clamp(correction[i], -lim, lim);
        velocity_integral_[i] = correction[i] / Ki[i];
      }
    }
  }
  Vector6d tau = n_hat_ - K_.cwiseProduct(s) - correction;
  for (int i = 0; i < 6; ++i)
    if (!active[static_cast<std::size_t>(i)]) tau[i] = 0.0;
  return tau;
}

void AdaptiveController::applied(const Vector6d& tau_applied, double dt_s) {
  momentum_integral_ += (tau_applied + d_hat_ - n_hat_) * dt_s;
}

Guidance::Guidance(std::vector<PlanWaypoint> plan, const ControlGains& gains) : plan_(std::move(plan)), gains_(gains) {}

bool Guidance::stop_at(std::size_t i) const {
  if (i + 1 >= plan_.size()) return true;
  const PlanWaypoint& b = plan_[i];
  if (b.kind == WaypointKind::kLineEnd) return true;
  const Eigen::Vector2d in = (b.position_m - plan_[i - 1].position_m).head<2>();
  const Eigen::Vector2d out = (plan_[i + 1].position_m - b.position_m).head<2>();
  if (in.norm() < 1e-6 || out.norm() < 1e-6) return true;
  return in.normalized().dot(out.normalized()) < std::cos(geo::deg_to_rad(30.0));
}

double Guidance::target_depth(const PlanWaypoint& a, const PlanWaypoint& b, double fraction, const PlantState& x,
                              const Eigen::Vector2d& tangent, const World& world) const {
  if (b.altitude_mode()) {
    // The shallower of the seabed here and a little ahead, so a rising seabed is met in time.
    const Eigen::Vector2d p = x.p_m.head<2>();
    const Eigen::Vector2d ahead = p + 5.0 * tangent;
    const double seabed = std::min(world.seabed.depth_at(p.x(), p.y()), world.seabed.depth_at(ahead.x(), ahead.y()));
    return std::max(0.0, seabed - b.altitude_m);
  }
  return a.position_m.z() + fraction * (b.position_m.z() - a.position_m.z());
}

void Guidance::next_leg(const Eigen::Vector2d& tangent, double speed) {
  const PlanWaypoint& b = plan_[leg_];
  if (!b.hold_yaw && tangent.norm() > 0.5) {
    // The ILOS integral at the end of a line says how hard the current pushed across it.
    const Eigen::Vector2d n(-tangent.y(), tangent.x());
    const double c_perp = speed * gains_.ilos_gain * y_int_ / gains_.lookahead_m;
    drift_world_mps_ += (c_perp - drift_world_mps_.dot(n)) * n;
  }
  ++leg_;
  y_int_ = 0.0;
  if (leg_ < plan_.size()) {
    const Eigen::Vector2d d = (plan_[leg_].position_m - plan_[leg_ - 1].position_m).head<2>();
    if (d.norm() > 1e-6 && gains_.ilos_gain > 0.0) {
      const Eigen::Vector2d t = d.normalized();
      const Eigen::Vector2d n(-t.y(), t.x());
      y_int_ = drift_world_mps_.dot(n) * gains_.lookahead_m / (gains_.ilos_gain * plan_[leg_].speed_mps);
    }
  }
}

GuidanceOutput Guidance::update(const PlantState& x, const World& world, double dt_s) {
  GuidanceOutput out;
  const Eigen::Matrix3d R = x.q.toRotationMatrix();
  const geo::RollPitchYaw rpy = geo::roll_pitch_yaw(x.q);
  const Eigen::Vector2d p = x.p_m.head<2>();
  const Eigen::Vector3d v_world = R * x.nu.head<3>();

  // Leg switching (possibly several legs in one step, e.g. zero-length legs).
  Eigen::Vector2d t = Eigen::Vector2d::UnitX();
  double L = 0.0, s = 0.0, e = 0.0;
  bool vertical = false;
  while (!complete()) {
    const PlanWaypoint& a = plan_[leg_ - 1];
    const PlanWaypoint& b = plan_[leg_];
    const Eigen::Vector2d d = (b.position_m - a.position_m).head<2>();
    L = d.norm();
    vertical = L < 0.5;
    if (vertical) {
      t = Eigen::Vector2d(std::cos(b.yaw_rad), std::sin(b.yaw_rad));
      const double z_d = target_depth(a, b, 1.0, x, t, world);
      const bool reached = std::abs(x.p_m.z() - z_d) < 0.3 && (p - b.position_m.head<2>()).norm() < 0.5;
      if (!reached) break;
      next_leg(Eigen::Vector2d::Zero(), b.speed_mps);
      continue;
    }
    t = d / L;
    const Eigen::Vector2d n(-t.y(), t.x());
    s = (p - a.position_m.head<2>()).dot(t);
    e = (p - a.position_m.head<2>()).dot(n);
    const double acceptance = b.hold_yaw ? gains_.hover_acceptance_m : gains_.line_acceptance_m;
    if (s < L - acceptance) break;
    next_leg(t, b.speed_mps);
  }

  double psi_d = rpy.yaw_rad;
  double z_d = x.p_m.z();
  Eigen::Vector2d v_d_world = Eigen::Vector2d::Zero();
  bool hover = true;
  TrackingError& err = out.error;
  err.leg = leg_;
  if (complete()) {
    // Station keeping at the last waypoint.
    const PlanWaypoint& b = plan_.back();
    psi_d = b.yaw_rad;
    z_d = b.altitude_mode() ? target_depth(b, b, 1.0, x, Eigen::Vector2d::Zero(), world) : b.position_m.z();
    const Eigen::Vector2d dp = p - b.position_m.head<2>();
    v_d_world = -gains_.position_gain_radps * dp;
    err.cross_track_m = dp.norm();
  } else {
    const PlanWaypoint& a = plan_[leg_ - 1];
    const PlanWaypoint& b = plan_[leg_];
    err.survey_line = b.kind == WaypointKind::kLineEnd || b.kind == WaypointKind::kHullRelative;
    if (vertical) {
      psi_d = b.yaw_rad;
      z_d = target_depth(a, b, 1.0, x, t, world);
      const Eigen::Vector2d dp = p - b.position_m.head<2>();
      v_d_world = -gains_.position_gain_radps * dp;
      err.cross_track_m = dp.norm();
    } else {
      const Eigen::Vector2d n(-t.y(), t.x());
      const double fraction = std::clamp(s / L, 0.0, 1.0);
      z_d = target_depth(a, b, fraction, x, t, world);
      err.cross_track_m = e;
      err.along_track_remaining_m = L - s;
      hover = b.hold_yaw;
      if (hover) {
        const double u = stop_at(leg_) ? std::min(b.speed_mps, gains_.stop_gain_radps * std::max(0.0, L - s) + 0.02)
                                       : b.speed_mps;
        v_d_world = u * t - gains_.position_gain_radps * e * n;
        const double start_yaw = a.hold_yaw ? a.yaw_rad : b.yaw_rad;
        psi_d = start_yaw + fraction * geo::angle_diff(b.yaw_rad, start_yaw);
        err.speed_error_mps = v_world.head<2>().dot(t) - u;
      } else {
        const double gamma = std::atan2(t.y(), t.x());
        const double Delta = gains_.lookahead_m;
        const double ye = e + gains_.ilos_gain * y_int_;
        psi_d = gamma - std::atan(ye / Delta);
        y_int_ += dt_s * Delta * e / (Delta * Delta + ye * ye);
        err.speed_error_mps = v_world.head<2>().dot(t) - b.speed_mps;
        out.nu_ref[0] = b.speed_mps;
      }
    }
  }
  err.hover = hover;
  err.depth_error_m = x.p_m.z() - z_d;
  err.heading_error_rad = geo::angle_diff(rpy.yaw_rad, psi_d);

  // Velocity references in body axes.
  const double zdot_ref = std::clamp(-gains_.depth_gain_radps * (x.p_m.z() - z_d), -gains_.max_vertical_speed_mps,
                                     gains_.max_vertical_speed_mps);
  const double R22 = std::max(0.2, R(2, 2));
  if (hover) {
    const double speed_limit = std::max(0.5, complete() ? 0.5 : plan_[leg_].speed_mps);
    if (v_d_world.norm() > speed_limit) v_d_world *= speed_limit / v_d_world.norm();
    const double c = std::cos(rpy.yaw_rad), sn = std::sin(rpy.yaw_rad);
    out.nu_ref[0] = c * v_d_world.x() + sn * v_d_world.y();
    out.nu_ref[1] = -sn * v_d_world.x() + c * v_d_world.y();
  }
  out.nu_ref[2] = (zdot_ref - R(2, 0) * x.nu[0] - R(2, 1) * x.nu[1]) / R22;
  out.nu_ref[4] = -gains_.pitch_gain_radps * rpy.pitch_rad;
  out.nu_ref[5] = std::clamp(gains_.heading_gain_radps * geo::angle_diff(psi_d, rpy.yaw_rad),
                             -gains_.max_yaw_rate_radps, gains_.max_yaw_rate_radps);
  out.active = {true, hover, true, false, true, true};
  return out;
}

}  // namespace auvkit::sim
