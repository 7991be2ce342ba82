// Guidance and adaptive control of the AUV.
//
// Guidance (per leg from waypoint A to B, horizontal unit tangent t, starboard normal n, along-track
// s = (p - A).t, cross-track e = (p - A).n, positive to starboard):
//   line mode (survey lines, transits): integral line-of-sight (ILOS; Borhaug, Pavlov and Pettersen 2008,
//   "Integral LOS control for path following of underactuated marine surface vessels in the presence of
//   constant ocean currents"; Fossen 2011 section 10.3.2):
//       psi_d = gamma - atan((e + kappa y_int) / Delta),   y_int' = Delta e / (Delta^2 + (e + kappa y_int)^2)
//   with gamma the leg's direction and Delta the lookahead; the integral builds the crab angle that a
//   cross current needs, so no steady cross-track error remains. Surge speed u_d = leg speed, sway free.
//   At each leg switch the world-frame drift implied by the integral, c_perp = U kappa y_int / Delta along n,
//   updates a drift estimate that initializes the next leg's integral (no re-acquisition after each turn).
//   hover mode (waypoints with a held heading, hull strips): the vehicle tracks the leg in position,
//       v_d,world = U_eff t - k_p e n,   U_eff = min(U, k_stop (L - s)) when the vehicle must stop at B,
//   rotated into body axes for surge and sway; heading interpolated between the waypoints' headings.
//   vertical legs (A and B on one vertical): position hold at B while the depth changes.
//   Depth: z_d from the waypoints (or seabed depth - altitude); zdot_ref = sat(-lambda_z (z - z_d), w_max),
//   w_ref = (zdot_ref - R_20 u - R_21 v) / R_22 (the body heave that gives that vertical speed);
//   r_ref = sat(lambda_psi wrap(psi_d - psi), r_max); q_ref = -lambda_theta theta (keep level).
//
// Control: computed torque in body axes with a lumped-uncertainty observer (a generalized-momentum
// disturbance observer, De Luca and Mattone 2003; Chen 2000 "A nonlinear disturbance observer").
// Nominal model (the controller's copy of the parameters, never told of changes):
//   M^ nu' = tau - n^(nu, eta) + d,   n^ = C^_RB(nu) nu + C^_A(nu) nu + D^(nu) nu + g^(eta)
// where d lumps every error: mass, added mass, damping, buoyancy, current (the controller uses nu over
// ground), thruster lag. With s = nu - nu_ref on the controlled DOFs:
//   tau = n^ - K s - d^,                                 K = diag(bandwidth_i M^_ii)
//   d^ = K_o (M^ nu - I),  I' = tau + d^ - n^    =>    d^' = K_o (d - d^)
// so M^ s' = -K s + (d - d^) (a_ref = 0: references change slowly). Projection: d^ is kept inside a box
// |d^_i| <= d_max,i (and I adjusted so the estimate does not wind up). With "adaptive": false the
// observer is off (d^ = 0) and a fixed-gain integral takes its place: tau = n^ - K s - K_i int(s) (PID on
// velocity with nominal feedforward), the baseline for the robustness comparison.
// Controlled DOFs: surge, heave, pitch, yaw always; sway in hover mode; roll is passive (CG below CB).
#pragma once

#include <array>
#include <cstddef>
#include <vector>

#include "sim/config.h"
#include "sim/vehicle/mission.h"
#include "sim/vehicle/vehicle_model.h"
#include "sim/world.h"

namespace auvkit::sim {

struct ControlGains {
  bool adaptive = true;
  // Velocity-loop bandwidths (1/s) for surge, sway, heave, roll (unused), pitch, yaw.
  Vector6d bandwidth_radps = (Vector6d() << 1.0, 1.0, 1.5, 0.0, 2.0, 1.5).finished();
  double observer_bandwidth_radps = 2.0;  // K_o
  double integral_bandwidth_radps = 0.3;  // K_i = this * K (only when adaptive is false)
  Vector6d disturbance_limit = (Vector6d() << 200.0, 200.0, 200.0, 50.0, 100.0, 100.0).finished();  // N, N m
  double depth_gain_radps = 0.4;     // lambda_z
  double heading_gain_radps = 1.0;   // lambda_psi
  double pitch_gain_radps = 1.0;     // lambda_theta
  double position_gain_radps = 0.5;  // k_p (hover)
  double stop_gain_radps = 0.4;      // k_stop (hover)
  double max_vertical_speed_mps = 0.5;
  double max_yaw_rate_radps = 0.4;
  double lookahead_m = 8.0;   // Delta
  double ilos_gain = 0.4;     // kappa
  double line_acceptance_m = 5.0;  // > the turning radius (U / r_max = 3.75 m)
  double hover_acceptance_m = 0.3;
};

// Reads the "control" object (keys in docs/sim/vehicle.md) and finishes it.
ControlGains read_control_gains(Config& control);

class AdaptiveController {
 public:
  AdaptiveController(const HydroParams& nominal, const ControlGains& gains);
  // tau for the controlled DOFs (others 0). active: which DOFs are controlled.
  Vector6d compute(const PlantState& x, const Vector6d& nu_ref, const std::array<bool, 6>& active, double dt_s);
  // The generalized force actually commanded after allocation (B f_cmd), for the observer.
  void applied(const Vector6d& tau_applied, double dt_s);
  const Vector6d& disturbance_estimate() const { return d_hat_; }
  bool adaptive() const { return gains_.adaptive; }

 private:
  HydroParams nominal_;
  ControlGains gains_;
  Matrix6d M_rb_, M_a_, M_;
  Vector6d K_;
  Vector6d d_hat_ = Vector6d::Zero();
  Vector6d momentum_integral_ = Vector6d::Zero();
  Vector6d velocity_integral_ = Vector6d::Zero();
  Vector6d n_hat_ = Vector6d::Zero();
  bool started_ = false;
};

// Tracking errors now (signs: positive cross-track to starboard of the leg; errors are actual - desired).
struct TrackingError {
  std::size_t leg = 0;        // index of the waypoint being approached
  bool hover = false;         // hover mode (position and held heading) or line mode (ILOS)
  bool survey_line = false;   // the leg ends at a line_end or hull_relative waypoint
  double cross_track_m = 0.0;
  double along_track_remaining_m = 0.0;
  double speed_error_mps = 0.0;  // along-track ground speed - leg speed (line mode)
  double depth_error_m = 0.0;    // z - z_d
  double heading_error_rad = 0.0;
};

struct GuidanceOutput {
  Vector6d nu_ref = Vector6d::Zero();
  std::array<bool, 6> active{};
  TrackingError error;
};

class Guidance {
 public:
  Guidance(std::vector<PlanWaypoint> plan, const ControlGains& gains);
  // Advances the leg when reached, integrates the ILOS state over dt_s and returns the references.
  GuidanceOutput update(const PlantState& x, const World& world, double dt_s);
  bool complete() const { return leg_ >= plan_.size(); }
  std::size_t leg() const { return leg_; }
  const std::vector<PlanWaypoint>& plan() const { return plan_; }

 private:
  void next_leg(const Eigen::Vector2d& tangent, double speed);
  bool stop_at(std::size_t i) const;
  double target_depth(const PlanWaypoint& from, const PlanWaypoint& to, double fraction, const PlantState& x,
                      const Eigen::Vector2d& tangent, const World& world) const;

  std::vector<PlanWaypoint> plan_;
  ControlGains gains_;
  std::size_t leg_ = 1;
  double y_int_ = 0.0;
  Eigen::Vector2d drift_world_mps_ = Eigen::Vector2d::Zero();  // from the ILOS integrals
};

}  // namespace auvkit::sim
