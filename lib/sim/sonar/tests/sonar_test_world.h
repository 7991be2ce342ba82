// Test scaffolding for the sonar models: an analytic RayCaster (the sea surface at z = 0, a flat seabed
// at a depth, spheres), a matching World, a sink that keeps every message, and sensor construction
// through the registry from a JSON object.
#pragma once

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "auvkit/common.pb.h"
#include "geo/rotation.h"
#include "msg/proto_io.h"
#include "sim/config.h"
#include "sim/raycast.h"
#include "sim/sensor.h"
#include "sim/sonar/sonar_sensors.h"
#include "sim/world.h"

namespace auvkit::sim::testing {

constexpr double kDeg = M_PI / 180.0;

struct TestSphere {
  uint64_t id;
  Eigen::Vector3d centre_m;
  double radius_m;
  float reflectivity = 0.5f;
};

class AnalyticCaster : public RayCaster {
 public:
  double seabed_depth_m = 30.0;
  float seabed_reflectivity = 0.3f;
  std::vector<TestSphere> spheres;

  void set_time(double) override {}
  void cast(std::span<const Ray> rays, std::span<RayHit> hits) const override {
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const Eigen::Vector3d o = rays[i].origin_m.cast<double>();
      const Eigen::Vector3d d = rays[i].direction.cast<double>();
      RayHit best;
      auto offer = [&](double t, HitKind kind, const Eigen::Vector3d& normal, float refl, uint64_t target) {
        if (t <= 0.0 || t > rays[i].max_range_m || t >= best.range_m) return;
        best.kind = kind;
        best.range_m = static_cast<float>(t);
        best.normal = normal.cast<float>();
        best.reflectivity = refl;
        best.target = target;
      };
      if (d.z() > 0)
        offer((seabed_depth_m - o.z()) / d.z(), HitKind::kSeabed, -Eigen::Vector3d::UnitZ(),
              seabed_reflectivity, 0);
      if (d.z() < 0) offer(-o.z() / d.z(), HitKind::kSurface, Eigen::Vector3d::UnitZ(), 0.0f, 0);
      for (const TestSphere& s : spheres) {
        // |o + t d - c|^2 = r^2, nearest root.
        const Eigen::Vector3d oc = o - s.centre_m;
        const double b = d.dot(oc);
        const double disc = b * b - (oc.squaredNorm() - s.radius_m * s.radius_m);
        if (disc < 0) continue;
        const double t = -b - std::sqrt(disc);
        offer(t, HitKind::kObject, (o + t * d - s.centre_m).normalized(), s.reflectivity, s.id);
      }
      hits[i] = best;
    }
  }
};

// A world whose seabed is flat at `depth_m` everywhere and whose objects are the caster's spheres.
inline World make_world(const AnalyticCaster& caster) {
  World w;
  w.seabed.origin_north_m = -5000;
  w.seabed.origin_east_m = -5000;
  w.seabed.cell_m = 10000;
  w.seabed.rows = w.seabed.columns = 2;
  w.seabed.depth_m.assign(4, static_cast<float>(caster.seabed_depth_m));
  w.seabed.backscatter.assign(4, caster.seabed_reflectivity);
  for (const TestSphere& s : caster.spheres) {
    WorldObject o;
    o.id = s.id;
    o.class_name = "mine_like";
    o.shape = ObjectShape::kSphere;
    o.position_m = s.centre_m;
    o.size_m = Eigen::Vector3d::Constant(2 * s.radius_m);
    o.reflectivity = s.reflectivity;
    w.objects.push_back(o);
  }
  return w;
}

struct Captured {
  std::string topic;
  uint64_t log_time_ns;
  std::string type;
  std::string bytes;
};

class CaptureSink : public msg::MessageSink {
 public:
  std::vector<Captured> messages;
  void write(std::string_view topic, uint64_t log_time_ns, const google::protobuf::Message& m) override {
    messages.push_back(
        {std::string(topic), log_time_ns, m.GetDescriptor()->full_name(), m.SerializeAsString()});
  }
  template <class M>
  M get(std::size_t i) const {
    M m;
    EXPECT_TRUE(m.ParseFromString(messages.at(i).bytes));
    return m;
  }
};

inline const SensorType& sensor_type(const std::string& type) {
  static const std::vector<SensorType> types = sonar_sensor_types();
  for (const SensorType& t : types) {
    if (t.type == type) return t;
  }
  throw std::runtime_error("no sensor type " + type);
}

inline std::unique_ptr<Sensor> make_sensor(const std::string& type, const nlohmann::json& keys,
                                           const World& world, double pitch_rad = 0.0, uint64_t seed = 1,
                                           double yaw_rad = 0.0) {
  Config c(keys, "test.json", "sensors[0]");
  geo::SensorMounting m;
  m.q_body_sensor = geo::from_roll_pitch_yaw(0.0, pitch_rad, yaw_rad);
  SensorBuildContext build{seed, &world};
  const SensorType& t = sensor_type(type);
  return t.make(c, "s", m, t.default_rate_hz, build);
}

// The vehicle at (0, 0, depth) heading north, level.
inline VehicleTruth truth_at_depth(double depth_m, double t_s = 0.0) {
  VehicleTruth v;
  v.t_s = t_s;
  v.stamp_ns = 1'700'000'000'000'000'000ULL + static_cast<uint64_t>(t_s * 1e9);
  v.T_world_body.p_m = Eigen::Vector3d(0, 0, depth_m);
  return v;
}

// Sample i of a packed uint8/uint16 array, in counts.
inline double counts(const SampleArray& a, std::size_t i) {
  const auto* d = reinterpret_cast<const unsigned char*>(a.data().data());
  if (a.format() == SAMPLE_FORMAT_UINT8) return d[i];
  return d[2 * i] | (d[2 * i + 1] << 8);
}
inline std::size_t sample_count(const SampleArray& a) {
  return a.data().size() / (a.format() == SAMPLE_FORMAT_UINT8 ? 1 : 2);
}

}  // namespace auvkit::sim::testing
