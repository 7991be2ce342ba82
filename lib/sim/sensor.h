// The simulated sensors' common shape: each samples the true vehicle state (and, for acoustic sensors,
// the world through a RayCaster) at its own rate and writes its messages, and the truth of what it saw,
// to a msg::MessageSink. The simulator (tools/auv_sim.cpp) calls sample() at every multiple of period_s()
// from the mission start, in time order across all sensors.
//
// A sensor draws its noise only from its own Rng (Rng::stream(seed, name)), so adding or removing a
// sensor from a scenario leaves the others' output byte-identical.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "geo/mounting.h"
#include "geo/pose.h"
#include "msg/proto_io.h"
#include "sim/config.h"
#include "sim/random.h"
#include "sim/raycast.h"
#include "sim/vehicle_truth.h"
#include "sim/world.h"

namespace auvkit::sim {

struct SensorContext {
  const VehicleTruth& truth;
  const World& world;
  const RayCaster& caster;
  msg::MessageSink& out;
};

class Sensor {
 public:
  Sensor(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng)
      : name_(std::move(name)), mounting_(std::move(mounting)), period_s_(1.0 / rate_hz), rng_(rng) {
    mounting_.sensor = name_;
  }
  virtual ~Sensor() = default;

  const std::string& name() const { return name_; }
  const geo::SensorMounting& mounting() const { return mounting_; }
  double period_s() const { return period_s_; }
  // The topics this sensor writes (its data topic first, then /truth/seen/... when it writes sightings).
  virtual std::vector<std::string> topics() const = 0;
  // Writes zero or more messages stamped ctx.truth.stamp_ns (a dropout writes none).
  virtual void sample(const SensorContext& ctx) = 0;

  geo::Pose3 sensor_pose(const VehicleTruth& truth) const { return truth.T_world_body * mounting_.T_body_sensor(); }

 protected:
  Rng& rng() { return rng_; }

 private:
  std::string name_;
  geo::SensorMounting mounting_;
  double period_s_;
  Rng rng_;
};

// Everything a sensor factory needs besides its own scenario object.
struct SensorBuildContext {
  uint64_t seed = 1;
  const World* world = nullptr;
};

// Builds a sensor from its scenario object (type-specific keys; "type", "name", "rate_hz" and "mounting"
// are read by the caller and passed in). Must call config.finish() itself.
using SensorFactory = std::function<std::unique_ptr<Sensor>(Config& config, const std::string& name,
                                                            const geo::SensorMounting& mounting, double rate_hz,
                                                            const SensorBuildContext& build)>;

struct SensorType {
  std::string type;         // the scenario's "type": "dvl", "imu", "fls", "sidescan", ...
  double default_rate_hz;   // when the scenario gives none
  std::string summary;      // one line for `auv-sim --list-sensors`
  SensorFactory make;
};

// Every sensor type, from the sensor modules' registration functions (sensors.cpp).
const std::vector<SensorType>& sensor_types();

}  // namespace auvkit::sim
