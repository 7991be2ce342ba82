// The navigation sensor models' building blocks, public so that tests (and other tools, such as a DVL
// decoder's tests) can check the geometry on its own. Scenario keys and error models:
// docs/sim/nav-sensors.md.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <vector>

#include "sim/sensor.h"

namespace auvkit::sim::nav {

// One registry entry per model (nav_sensors.cpp lists them).
SensorType dvl_type();
SensorType imu_type();
SensorType ahrs_type();
SensorType depth_type();
SensorType altimeter_type();
SensorType gnss_type();
SensorType usbl_type();
SensorType lbl_type();

// ---- DVL -------------------------------------------------------------------------------------------

// Unit pointing vectors of a Janus array in the DVL frame (x forward, y starboard, z down, the face
// looking along +z). Beam i (id i + 1) is tilted `beam_angle_rad` from +z at azimuth
//   phi_i = azimuth_offset_rad + i * 2 pi / count   (from +x toward +y)
//   d_i = (sin(a) cos(phi_i), sin(a) sin(phi_i), cos(a))
// With 4 beams and the default 45 deg offset: beam 1 forward-starboard, 2 aft-starboard, 3 aft-port,
// 4 forward-port (the "X" layout of Nortek DVLs and of Teledyne RDI heads mounted 45 deg off).
std::vector<Eigen::Vector3d> janus_beam_directions(int count, double beam_angle_rad,
                                                   double azimuth_offset_rad);

struct DvlSolution {
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // (m/s)^2
};

// Weighted least squares of the 3-D velocity from beam velocities b_i = d_i . v + e_i, e_i ~ N(0, s_i^2):
//   v = (D^T W D)^-1 D^T W b,   cov(v) = (D^T W D)^-1,   W = diag(1 / s_i^2)
// (3 beams: the exact solution). nullopt with fewer than 3 beams or a singular geometry.
// A zero stddev is treated as 1e-6 m/s so that noise-free simulations still solve.
std::optional<DvlSolution> solve_beam_velocities(const std::vector<Eigen::Vector3d>& directions,
                                                 const std::vector<double>& beam_velocity_mps,
                                                 const std::vector<double>& beam_stddev_mps);

// ---- IMU -------------------------------------------------------------------------------------------

// Specific force at a point r (lever arm, body axes) of a rigid body, in world axes:
//   f_world = a_world + R_world_body (w x (w x r)) - g_world,   g_world = (0, 0, g)
// (the angular-acceleration term w' x r is neglected: VehicleTruth carries no w'). An accelerometer at
// rest measures the reaction to gravity, -g: "up" = -z in FSD axes.
Eigen::Vector3d specific_force_world(const VehicleTruth& truth, const Eigen::Vector3d& lever_arm_body_m,
                                     double gravity_mps2);

// Noise density to per-sample standard deviation: sigma = density * sqrt(rate_hz).
//   ARW deg/sqrt(h) -> rad/s/sqrt(Hz): * (pi / 180) / 60;   VRW m/s/sqrt(h) -> m/s^2/sqrt(Hz): / 60.
double arw_to_rad_per_sqrt_s(double arw_deg_per_sqrt_h);
double vrw_to_mps2_per_sqrt_hz(double vrw_mps_per_sqrt_h);

// ---- Pressure --------------------------------------------------------------------------------------

// Hydrostatic absolute pressure p = p_atm + rho g z, and its inverse.
struct Hydrostatics {
  double atmospheric_pa = 101325.0;
  double water_density_kgpm3 = 1025.0;  // sea water
  double gravity_mps2 = 9.80665;        // standard gravity
  double pressure_pa(double depth_m) const {
    return atmospheric_pa + water_density_kgpm3 * gravity_mps2 * depth_m;
  }
  double depth_m(double pressure_pa) const {
    return (pressure_pa - atmospheric_pa) / (water_density_kgpm3 * gravity_mps2);
  }
};

// ---- Acoustic positioning --------------------------------------------------------------------------

struct Multilateration {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();             // world NED; z is the given depth
  Eigen::Matrix2d horizontal_covariance = Eigen::Matrix2d::Zero();  // m^2 over (north, east)
  int iterations = 0;
};

// Horizontal position from slant ranges to beacons at known positions and a known depth z:
//   minimise sum_i (|p - b_i| - r_i)^2 / s^2 over p = (x, y, z)
// by Gauss-Newton from `initial_m` (x, y; z fixed); cov = s^2 (J^T J)^-1. nullopt with fewer than 3
// ranges, a singular geometry (collinear beacons seen from above their line) or no convergence.
std::optional<Multilateration> multilaterate_at_depth(const std::vector<Eigen::Vector3d>& beacons_m,
                                                      const std::vector<double>& ranges_m, double depth_m,
                                                      double range_stddev_m,
                                                      const Eigen::Vector2d& initial_m);

}  // namespace auvkit::sim::nav
