// Where a sensor sits on the vehicle, and mapping sensor measurements into the world.
//
// A sensor frame is fixed to the sensor; its axes are those the sensor's own data use (a sonar module
// documents its frame). Where a sensor has no convention of its own, it uses the body axes (forward,
// starboard, down). Cameras use the optical frame (x right, y down, z along the optical axis), see
// q_fsd_optical(). The mission metadata stores one SensorMounting per sensor.
#pragma once

#include <Eigen/Geometry>
#include <optional>
#include <string>

#include "geo/geodetic.h"
#include "geo/pose.h"

namespace auvkit::geo {

struct SensorMounting {
  std::string sensor;  // the name in the sensor's topics ("/sonar/sss/<name>")
  // p_body_sensor: the sensor frame's origin (its acoustic or optical centre) in the body frame, metres.
  Eigen::Vector3d lever_arm_body_m = Eigen::Vector3d::Zero();
  // R_body_sensor: sensor axes expressed in body axes, a unit quaternion.
  Eigen::Quaterniond q_body_sensor = Eigen::Quaterniond::Identity();

  // T_body_sensor = [R_body_sensor | p_body_sensor]. Named for its frames (STYLE.md section 9).
  // NOLINTNEXTLINE(readability-identifier-naming)
  Pose3 T_body_sensor() const { return {q_body_sensor, lever_arm_body_m}; }

  // What is wrong ("sss_port: q_body_sensor has norm 0.5, must be 1 (+-1e-6)"), or nullopt when valid:
  // a non-empty name, a finite lever arm, and a finite quaternion with |norm - 1| <= 1e-6.
  std::optional<std::string> check() const;
};

// T_world_sensor = T_world_body * T_body_sensor.
inline Pose3 sensor_pose(const Pose3& T_world_body, const SensorMounting& m) {
  return T_world_body * m.T_body_sensor();
}

// A point measured in the sensor frame, in world NED:
//   p_world = R_world_body (R_body_sensor p_sensor + p_body_sensor) + p_world_body
inline Eigen::Vector3d sensor_point_to_world(const Pose3& T_world_body, const SensorMounting& m,
                                             const Eigen::Vector3d& p_sensor_m) {
  return T_world_body * (m.T_body_sensor() * p_sensor_m);
}

// The same point as latitude, longitude and height, through the mission's local frame.
inline GeodeticPoint sensor_point_to_geodetic(const LocalFrame& world, const Pose3& T_world_body,
                                              const SensorMounting& m, const Eigen::Vector3d& p_sensor_m) {
  return world.to_geodetic(sensor_point_to_world(T_world_body, m, p_sensor_m));
}

// R_fsd_optical: a camera optical frame (x right, y down, z forward) in forward-starboard-down axes, for a
// camera looking straight ahead. Its columns are the optical axes in FSD: x = (0,1,0), y = (0,0,1),
// z = (1,0,0). A downward-looking camera is q_body_camera = from_roll_pitch_yaw(0, -pi/2, 0) *
// q_fsd_optical().
Eigen::Quaterniond q_fsd_optical();

}  // namespace auvkit::geo
