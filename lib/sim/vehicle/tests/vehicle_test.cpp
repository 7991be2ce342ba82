#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "eval/mesh_tree.h"
#include "geo/rotation.h"
#include "sim/vehicle/tracking_trial.h"
#include "sim/vehicle/vehicle_sim.h"

namespace auvkit::sim {
namespace {

constexpr double kDt = 0.01;

HydroParams deep_water(HydroParams h) {
  h.height_m = 1e-3;  // surface emergence far away for tests that start deep
  return h;
}

// Equal added mass in surge, sway and heave: no Munk moment, so straight motion is an equilibrium of the
// plant alone (the preset, like the finless Girona 500, is directionally unstable without its controller).
HydroParams no_munk(HydroParams h) {
  h.added_mass.head<3>().setConstant(30.0);
  return h;
}

const Vector6d kPriorities = (Vector6d() << 1, 3, 100, 0.01, 30, 100).finished();

// --- plant ---------------------------------------------------------------------------------------

TEST(Plant, PositivelyBuoyantVehicleRisesToItsFloatingDepthAndLevels) {
  const HydroParams h = girona500_preset().hydro;
  Plant plant(h);
  PlantState x;
  x.p_m = {0.0, 0.0, 3.0};
  x.q = geo::from_roll_pitch_yaw(0.2, -0.1, 0.5);
  for (int i = 0; i < 60000; ++i) plant.step(x, Vector6d::Zero(), Eigen::Vector3d::Zero(), kDt);
  // B (z + h/2) / h = W  =>  z = h W / B - h / 2 = 1.0 * 1765.8 / 1770.8 - 0.5 = 0.49718 m.
  const double z_float = h.height_m * h.weight_n() / h.buoyancy_n() - 0.5 * h.height_m;
  EXPECT_NEAR(z_float, 0.497176, 1e-5);
  EXPECT_NEAR(x.p_m.z(), z_float, 1e-3);
  const geo::RollPitchYaw rpy = geo::roll_pitch_yaw(x.q);
  EXPECT_NEAR(rpy.roll_rad, 0.0, 1e-3);  // CG below CB rights the vehicle
  EXPECT_NEAR(rpy.pitch_rad, 0.0, 1e-3);
  EXPECT_LT(x.nu.norm(), 1e-3);
}

TEST(Plant, ConstantSurgeThrustGivesTheSpeedWhereDampingBalancesIt) {
  HydroParams h = no_munk(deep_water(girona500_preset().hydro));
  h.net_buoyancy_n = 0.0;
  Plant plant(h);
  PlantState x;
  x.p_m.z() = 50.0;
  Vector6d tau = Vector6d::Zero();
  tau[0] = 120.0;
  for (int i = 0; i < 6000; ++i) plant.step(x, tau, Eigen::Vector3d::Zero(), kDt);
  // X = X_u u + X_uu u^2 => u = (-20 + sqrt(20^2 + 4 * 50 * 120)) / (2 * 50) = 1.3621 m/s.
  EXPECT_NEAR(x.nu[0], (-20.0 + std::sqrt(400.0 + 24000.0)) / 100.0, 1e-4);
  EXPECT_NEAR(x.nu[0], 1.3621, 1e-4);
  EXPECT_NEAR(x.nu.tail<5>().norm(), 0.0, 1e-6);
}

TEST(Plant, SteadySpeedThroughTheWaterIsTheSameInACurrent) {
  HydroParams h = no_munk(deep_water(girona500_preset().hydro));
  h.net_buoyancy_n = 0.0;
  Plant plant(h);
  PlantState x;
  x.p_m.z() = 50.0;
  Vector6d tau = Vector6d::Zero();
  tau[0] = 120.0;
  for (int i = 0; i < 6000; ++i) plant.step(x, tau, Eigen::Vector3d(0.5, 0.0, 0.0), kDt);
  // The current adds to the speed over ground; the damping sees the relative speed 1.3621 m/s.
  EXPECT_NEAR(x.nu[0], 1.3621 + 0.5, 1e-4);
}

TEST(Plant, EnergyIsConservedWithoutDampingAndTheQuaternionStaysUnit) {
  HydroParams h = deep_water(girona500_preset().hydro);
  h.damping_linear.setZero();
  h.damping_quadratic.setZero();
  Plant plant(h);
  PlantState x;
  x.p_m.z() = 100.0;
  x.q = geo::from_roll_pitch_yaw(0.3, 0.2, 1.0);
  x.nu << 1.0, 0.3, -0.2, 0.4, -0.3, 0.5;
  const double e0 = plant.energy_j(x);
  double max_q_error = 0.0;
  for (int i = 0; i < 6000; ++i) {
    plant.step(x, Vector6d::Zero(), Eigen::Vector3d::Zero(), kDt);
    max_q_error = std::max(max_q_error, std::abs(x.q.norm() - 1.0));
  }
  EXPECT_NEAR(plant.energy_j(x), e0, 1e-6 * std::abs(e0) + 1e-3);
  EXPECT_LT(max_q_error, 1e-12);
}

TEST(Plant, PureYawRateIntegratesToTheHeading) {
  HydroParams h = deep_water(girona500_preset().hydro);
  h.damping_linear.setZero();
  h.damping_quadratic.setZero();
  h.net_buoyancy_n = 0.0;
  Plant plant(h);
  PlantState x;
  x.p_m.z() = 100.0;
  x.nu[5] = 0.1;
  for (int i = 0; i < 1000; ++i) plant.step(x, Vector6d::Zero(), Eigen::Vector3d::Zero(), kDt);
  EXPECT_NEAR(geo::roll_pitch_yaw(x.q).yaw_rad, 1.0, 1e-9);  // 0.1 rad/s for 10 s
  EXPECT_NEAR(x.nu[5], 0.1, 1e-12);
}

// --- thrusters -----------------------------------------------------------------------------------

TEST(ThrustAllocator, ReproducesAFeasibleWrenchExactly) {
  const VehicleModel m = girona500_preset();
  ThrustAllocator alloc(m.thrusters, kPriorities);
  Vector6d tau;
  tau << 80.0, 20.0, -30.0, 0.0, 5.0, 10.0;
  const Eigen::VectorXd f = alloc.allocate(tau);
  EXPECT_LT((alloc.wrench(f) - tau).norm(), 1e-6);
  // N = 0.4 (f_port - f_stbd) = 10, X = f_port + f_stbd = 80 -> 52.5 and 27.5 N.
  EXPECT_NEAR(f[0], 52.5, 1e-6);
  EXPECT_NEAR(f[1], 27.5, 1e-6);
  // Sway thruster 20 N; heave Z = f_bow + f_stern = -30, M = -0.55 f_bow + 0.55 f_stern = 5.
  EXPECT_NEAR(f[4], 20.0, 1e-6);
  EXPECT_NEAR(f[2], -15.0 - 5.0 / 1.1, 1e-6);
}

TEST(ThrustAllocator, SaturatedSurgeGivesWayToTheYawMoment) {
  const VehicleModel m = girona500_preset();
  ThrustAllocator alloc(m.thrusters, kPriorities);
  Vector6d tau = Vector6d::Zero();
  tau[0] = 300.0;  // more than the 240 N of both surge thrusters
  tau[5] = 7.0;
  const Eigen::VectorXd f = alloc.allocate(tau);
  // Unlimited: port 158.75, starboard 141.25 N. Port (furthest over) is fixed at 120 N; starboard alone
  // then minimizes w_X (f - 180)^2 + w_N (0.4 f - 41)^2 with w = priority / capacity^2 (capacity X 240 N,
  // N 96 N m): f = (180 w_X + 16.4 w_N) / (w_X + 0.16 w_N) = 103.2 N, so N = 6.7 of the 7 N m asked
  // (surge gets 223 of the 300 N).
  const double wx = 1.0 / (240.0 * 240.0), wn = 100.0 / (96.0 * 96.0);
  EXPECT_DOUBLE_EQ(f[0], 120.0);
  EXPECT_NEAR(f[1], (180.0 * wx + 16.4 * wn) / (wx + 0.16 * wn), 1e-6);
  EXPECT_NEAR(alloc.wrench(f)[5], 6.7, 0.05);
  EXPECT_NEAR(alloc.wrench(f)[0], 223.2, 0.1);
}

TEST(ThrusterBank, FirstOrderLagReaches63PercentAfterOneTimeConstant) {
  Thruster t;
  t.time_constant_s = 0.2;
  ThrusterBank bank({t});
  Eigen::VectorXd cmd(1);
  cmd << 50.0;
  for (int i = 0; i < 20; ++i) bank.update(cmd, 0.01);
  EXPECT_NEAR(bank.thrust_n()[0], 50.0 * (1.0 - std::exp(-1.0)), 1e-9);
}

}  // namespace
}  // namespace auvkit::sim
