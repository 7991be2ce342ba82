// The true state of the vehicle at one instant (from the vehicle simulation, read by every sensor model).
// In its own header so that the vehicle model (sim_vehicle) builds without protobuf; sensor.h includes it.
#pragma once

#include <Eigen/Core>
#include <cstdint>

#include "geo/pose.h"

namespace auvkit::sim {

struct VehicleTruth {
  double t_s = 0.0;        // since mission start
  uint64_t stamp_ns = 0;   // Unix ns: mission start + t_s
  geo::Pose3 T_world_body;  // body origin and attitude in world NED
  Eigen::Vector3d velocity_body_mps = Eigen::Vector3d::Zero();  // over ground, body axes
  Eigen::Vector3d angular_velocity_body_radps = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration_world_mps2 = Eigen::Vector3d::Zero();  // over ground, world NED
  Eigen::Vector3d current_world_mps = Eigen::Vector3d::Zero();        // water velocity at the vehicle

  Eigen::Vector3d velocity_world_mps() const { return T_world_body.rotate(velocity_body_mps); }
};

}  // namespace auvkit::sim
