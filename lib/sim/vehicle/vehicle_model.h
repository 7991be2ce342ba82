// The AUV plant: 6-DOF rigid-body and hydrodynamic model, thrusters and thrust allocation.
//
// Equations of motion (Fossen, "Handbook of Marine Craft Hydrodynamics and Motion Control", 2011, ch. 6-7,
// with the current as in section 10.3):
//   M_RB nu' + C_RB(nu) nu + M_A nu_r' + C_A(nu_r) nu_r + D(nu_r) nu_r + g(eta) = tau
//   nu = [u v w p q r] body velocity over ground, nu_r = nu - nu_c, nu_c = [R^T v_c_world; 0]
//   for a current constant in the world frame nu_c' = [-omega x v_c_body; 0], so
//   (M_RB + M_A) nu' = tau - C_RB(nu) nu - C_A(nu_r) nu_r - D(nu_r) nu_r - g(eta) + M_A nu_c'
// Rigid body about the body origin o (= centre of buoyancy by default), CG at r_g (Fossen eq. 3.44):
//   M_RB = [ m I3, -m S(r_g) ; m S(r_g), I_o ],   I_o = I_g - m S(r_g)^2,  I_g = diag(Ixx, Iyy, Izz)
// Coriolis-centripetal from any symmetric M = [M11 M12; M21 M22] (Fossen Thm 3.2, eq. 3.46):
//   C(nu) = [ 0, -S(M11 v1 + M12 v2) ; -S(M11 v1 + M12 v2), -S(M21 v1 + M22 v2) ]     (v1 linear, v2 angular)
//   used for C_RB (with M_RB, nu) and C_A (with M_A = diag(added mass), nu_r); nu^T C nu = 0.
// Damping: D(nu_r) = diag(D_lin) + diag(D_quad .* |nu_r|)   (linear skin friction + quadratic drag)
// Restoring (Fossen eq. 4.6): W = m g, B = W + net_buoyancy (positive: the vehicle floats),
//   f_g = R^T [0 0 W]^T, f_b = -R^T [0 0 B_eff]^T,  g(eta) = -[ f_g + f_b ; r_g x f_g + r_b x f_b ]
//   with B_eff = B * clamp((z + h/2) / h, 0, 1): near the surface the hull (height h) emerges, so a
//   positively buoyant vehicle floats at z = h (W/B) - h/2 instead of flying out of the water.
// Kinematics: p' = R(q) v1,  q' = 1/2 q (x) [0, v2]  (unit quaternion, no gimbal lock; renormalized each step).
//
// Thrusters: thruster i at r_i with unit direction e_i pushes f_i e_i, so tau = B f with the 6 x n
// configuration matrix columns B_i = [e_i ; r_i x e_i]. f_i is limited to [-max_reverse, max_forward] and
// follows its command through a first-order lag, f' = (f_cmd - f) / T_i (discretized exactly per step).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <string>
#include <vector>

#include "sim/config.h"

namespace auvkit::sim {

using Vector6d = Eigen::Matrix<double, 6, 1>;
using Matrix6d = Eigen::Matrix<double, 6, 6>;

inline Eigen::Matrix3d skew(const Eigen::Vector3d& a) {
  Eigen::Matrix3d s;
  s << 0.0, -a.z(), a.y(), a.z(), 0.0, -a.x(), -a.y(), a.x(), 0.0;
  return s;
}

// Rigid-body and hydrodynamic parameters, body axes (x forward, y starboard, z down), SI units. Signs:
// added mass and damping are given as positive magnitudes (Fossen's -X_u_dot, -X_u, -X_u|u|).
struct HydroParams {
  double mass_kg = 180.0;
  Eigen::Vector3d inertia_kgm2{20.0, 40.0, 40.0};  // about the CG, principal axes
  Eigen::Vector3d r_g_m{0.0, 0.0, 0.05};            // CG in body axes (below the CB: passive roll/pitch stiffness)
  Eigen::Vector3d r_b_m{0.0, 0.0, 0.0};             // CB in body axes
  Vector6d added_mass = (Vector6d() << 30.0, 100.0, 120.0, 5.0, 20.0, 20.0).finished();  // kg, kg m^2
  Vector6d damping_linear = (Vector6d() << 20.0, 40.0, 60.0, 10.0, 30.0, 30.0).finished();
  Vector6d damping_quadratic = (Vector6d() << 50.0, 150.0, 200.0, 10.0, 40.0, 40.0).finished();
  double net_buoyancy_n = 5.0;  // B - W
  double height_m = 1.0;        // hull height for the surface emergence
  double gravity_mps2 = 9.81;

  double weight_n() const { return mass_kg * gravity_mps2; }
  double buoyancy_n() const { return weight_n() + net_buoyancy_n; }
  Matrix6d rigid_body_mass() const;
  Matrix6d mass_matrix() const;  // M_RB + M_A
};

struct Thruster {
  std::string name;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();    // body axes
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();    // unit, body axes: positive thrust pushes this way
  double max_forward_n = 120.0;
  double max_reverse_n = 80.0;  // magnitude
  double time_constant_s = 0.15;

  double clamp(double f_n) const;
};

// A vehicle as the scenario describes it.
struct VehicleModel {
  std::string preset = "girona500";
  HydroParams hydro;
  std::vector<Thruster> thrusters;
  double rate_hz = 100.0;  // integration and control rate
};

// Girona-500-like hovering AUV, 180 kg, 1.5 m x 1 m x 1 m: 2 surge thrusters aft (port, starboard), 2 heave
// thrusters (fore, aft), 1 sway thruster amidships, 120 N forward / 80 N reverse each; 5 N positively
// buoyant. Surveys at 1.5 m/s (drag 142.5 N of the 240 N available; top speed 2.0 m/s), hovers and crabs.
// Finless, so directionally unstable (Munk moment (Y_v_dot - X_u_dot) u v) without its heading controller.
VehicleModel girona500_preset();
std::vector<std::string> vehicle_presets();

// The vehicle from the scenario's "vehicle" object: "preset", then any parameter overridden (see
// docs/sim/vehicle.md). Reads only the model keys (the caller reads "control" and "events" and finishes).
VehicleModel read_vehicle_model(Config& vehicle);

// State of the plant: position in world NED, attitude q_world_body, body velocity over ground.
struct PlantState {
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  Vector6d nu = Vector6d::Zero();
};

struct PlantDerivative {
  Eigen::Vector3d p_dot = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_dot = Eigen::Vector4d::Zero();  // (w, x, y, z)
  Vector6d nu_dot = Vector6d::Zero();
};

// C(nu) nu from the mass matrix M (Fossen Thm 3.2), without forming C.
Vector6d coriolis_times(const Matrix6d& M, const Vector6d& nu);
// Restoring forces g(eta) of the parameters at depth z_m and attitude q.
Vector6d restoring(const HydroParams& hydro, double z_m, const Eigen::Quaterniond& q);

class Plant {
 public:
  explicit Plant(const HydroParams& hydro);
  void set_hydro(const HydroParams& hydro);
  const HydroParams& hydro() const { return hydro_; }

  // The equations of motion above with generalized force tau (body) and a world-frame current.
  PlantDerivative derivative(const PlantState& x, const Vector6d& tau, const Eigen::Vector3d& current_world_mps) const;
  // One classical Runge-Kutta (RK4) step of dt_s with tau held; the quaternion renormalized after.
  void step(PlantState& x, const Vector6d& tau, const Eigen::Vector3d& current_world_mps, double dt_s) const;
  // Kinetic (1/2 nu^T M nu) plus potential (B z_b - W z_g, z down) energy; conserved without damping, thrust,
  // current and surface emergence.
  double energy_j(const PlantState& x) const;

 private:
  HydroParams hydro_;
  Matrix6d M_rb_;
  Matrix6d M_a_;
  Matrix6d M_inv_;
};

// Thrust allocation: f = argmin || W^(1/2) (B f - tau) ||^2 + eps ||f||^2, the weighted pseudo-inverse
//   f = (B^T W B + eps I)^-1 B^T W tau,
// W_i = priority_i / capacity_i^2 ranks the degrees of freedom when the thrust is not enough (capacity_i =
// sum_j |B_ij| max_forward_j normalizes newtons against newton-metres). Saturation by redistribution
// (Bodson 2002, "Evaluation of optimization methods for control allocation"): the thruster whose demand
// exceeds its limit the most is fixed at the limit, its force is taken out of tau, and the rest is
// allocated again over the remaining thrusters, until no free thruster saturates.
class ThrustAllocator {
 public:
  ThrustAllocator(std::vector<Thruster> thrusters, const Vector6d& dof_priorities);
  Eigen::VectorXd allocate(const Vector6d& tau) const;
  Vector6d wrench(const Eigen::VectorXd& thrust_n) const { return B_ * thrust_n; }
  const Eigen::MatrixXd& configuration() const { return B_; }
  const std::vector<Thruster>& thrusters() const { return thrusters_; }
  // Whether any thruster can push along / turn about DOF i (|row i of B| > 0).
  bool actuated(int dof) const;

 private:
  Eigen::MatrixXd solve(const std::vector<int>& free) const;  // pseudo-inverse over the free thrusters

  std::vector<Thruster> thrusters_;
  Eigen::MatrixXd B_;       // 6 x n
  Eigen::MatrixXd P_all_;   // n x 6, every thruster free
  Vector6d weights_;  // W
};

// Thruster forces that follow their commands with first-order lags.
class ThrusterBank {
 public:
  explicit ThrusterBank(const std::vector<Thruster>& thrusters);
  // f += (1 - exp(-dt / T)) (f_cmd - f), the exact response to a command held over dt.
  void update(const Eigen::VectorXd& command_n, double dt_s);
  const Eigen::VectorXd& thrust_n() const { return thrust_n_; }

 private:
  Eigen::VectorXd time_constant_s_;
  Eigen::VectorXd thrust_n_;
};

}  // namespace auvkit::sim
