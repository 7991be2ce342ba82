// A landmark seen from the vehicle: where a detection (or a track's update) puts an object in the body frame
// at one instant. The common input of the two landmark back ends: the pose graph's landmark observations
// (mission_graph.h) and the EKF submap SLAM (lib/submap). Plain data: the readers
// (lib/tools/mission_inputs.h) convert the sonar's polar measurement and the sensor mounting into it.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <string>

namespace auvkit::posegraph {

struct LandmarkSighting {
  std::uint64_t stamp_ns = 0;  // when the object was seen (the source ping's stamp)
  // The object's position relative to the body origin, in body axes (forward-starboard-down), metres.
  Eigen::Vector3d p_body_m = Eigen::Vector3d::Zero();
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();  // of p_body_m, m^2
  // The tracker's id when /track associated the detection; nullopt: the back end associates it itself.
  std::optional<std::uint64_t> track_id;
  std::string source;              // the topic it came from ("/detect/sss/port")
  std::uint64_t detection_id = 0;  // Detection::id within that topic
  std::string class_name;          // the detector's class ("object", "mine_like", ...)
};

}  // namespace auvkit::posegraph
