// Small helpers the navigation sensor models share (private to lib/sim/nav).
#pragma once

#include <google/protobuf/repeated_field.h>

#include <Eigen/Core>
#include <string>

#include "foxglove/Vector3.pb.h"
#include "sim/config.h"

namespace auvkit::sim::nav {

inline void set_vector(foxglove::Vector3* out, const Eigen::Vector3d& v) {
  out->set_x(v.x());
  out->set_y(v.y());
  out->set_z(v.z());
}

// Row-major 3x3 (docs/format.md, "Units and names").
inline void set_covariance(google::protobuf::RepeatedField<double>* out, const Eigen::Matrix3d& m) {
  out->Clear();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) out->Add(m(r, c));
  }
}

// Every sensor's data topic is configurable ("topic"), defaulting to the convention of docs/format.md.
inline std::string read_topic(Config& c, const std::string& fallback) {
  std::string topic = c.string("topic", fallback);
  if (topic.empty() || topic[0] != '/') c.fail("topic", "must start with '/', got \"" + topic + "\"");
  return topic;
}

}  // namespace auvkit::sim::nav
