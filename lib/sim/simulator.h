// A whole simulated mission: the scenario file read into a world, a vehicle with its mission plan and a
// set of sensors, then stepped from start to end, every sensor sampled at its rate, everything written to
// one .auv with the /truth/* channels beside the sensor channels (docs/tools/auv-sim.md).
//
// Time: the vehicle integrates at a fixed step dt (VehicleSimulation::dt_s()). A sensor with period T is
// sampled at the first step at or after each k T (so a 15 Hz sonar over a 200 Hz plant is stamped at most
// dt late; its stamp is the step's exact time, and /truth/pose holds the pose at that same stamp).
// Order: at each step, drifting objects are moved (RayCaster::set_time), the sensors due are sampled in
// scenario order, then /truth/pose is written if any sensor was due (or the truth rate asks for it).
//
// Determinism: every random draw comes from Rng::stream(seed, <part name>), there is no wall-clock time in
// the output, and the loop is single-threaded, so the same scenario and seed give the same bytes.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "core/io.h"
#include "log/writer.h"
#include "sim/sensor.h"
#include "sim/world.h"

namespace auvkit::sim {

class VehicleSimulation;

// What the command line may change in the scenario.
struct ScenarioOverrides {
  std::optional<uint64_t> seed;
  std::optional<double> duration_s;
  std::optional<uint64_t> start_time_ns;
};

// Optional outputs beside the .auv.
struct RunOptions {
  // When set, the side-scan pings of `xtf_sensor` (default: the scenario's first side-scan) also go to
  // this sink as a native Triton XTF file, with the sonar's true position and attitude in each ping
  // header (for the XTF decoder's round trip against truth). The caller commits the sink.
  core::ByteSink* xtf = nullptr;
  std::string xtf_sensor;
  // Called now and then with (simulated s, total s).
  std::function<void(double, double)> progress;
};

struct SimulationStats {
  double simulated_s = 0.0;
  uint64_t steps = 0;
  uint64_t messages = 0;
  std::map<std::string, uint64_t, std::less<>> messages_by_topic;
  bool mission_complete = false;
  uint64_t xtf_pings = 0;
  double rms_cross_track_m = 0.0;  // of the plan's tracking, after acquisition of each leg
  double max_cross_track_m = 0.0;
};

class Simulator {
 public:
  // Reads and checks the whole scenario (throws core::InputError naming `file` and the JSON path); loads
  // meshes and GeoTIFFs relative to the scenario's directory; builds the ray caster.
  Simulator(const nlohmann::json& scenario, const std::string& file, const ScenarioOverrides& overrides = {});
  ~Simulator();

  const std::string& name() const { return name_; }
  uint64_t seed() const { return seed_; }
  uint64_t start_time_ns() const { return start_ns_; }
  // The duration the run will have: the scenario's duration_s, else the mission plan's until complete
  // (capped by max_duration_s).
  double duration_s() const { return duration_s_; }
  const World& world() const { return *world_; }
  const std::vector<std::unique_ptr<Sensor>>& sensors() const { return sensors_; }

  // Runs the mission and writes everything to `mcap` (metadata records first). Throws core::UsageError
  // when options.xtf is set and the scenario has no such side-scan.
  SimulationStats run(log::McapWriter& mcap, const RunOptions& options = {});

 private:
  std::string file_;
  std::string name_;
  std::string description_;
  std::string vehicle_name_;
  uint64_t seed_ = 1;
  uint64_t start_ns_ = 0;
  double duration_s_ = 0.0;
  double max_duration_s_ = 0.0;
  bool duration_given_ = false;
  double truth_pose_rate_hz_ = 0.0;
  double truth_objects_rate_hz_ = 1.0;
  bool write_seabed_ = true;
  bool write_meshes_ = true;
  std::unique_ptr<World> world_;
  std::unique_ptr<RayCaster> caster_;
  std::unique_ptr<VehicleSimulation> vehicle_;
  std::vector<std::unique_ptr<Sensor>> sensors_;
};

// Reads a scenario file (JSON with comments) into a Simulator.
std::unique_ptr<Simulator> load_scenario(const std::filesystem::path& file, const ScenarioOverrides& overrides = {});

}  // namespace auvkit::sim
