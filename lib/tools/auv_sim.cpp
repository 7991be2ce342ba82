#include "tools/auv_sim.h"

#include <chrono>
#include <iostream>

#include "core/error.h"
#include "core/progress.h"
#include "core/summary.h"
#include "core/time.h"
#include "sim/sensor.h"
#include "sim/simulator.h"
#include "tools/log_io.h"

namespace auvkit::tools {
namespace {

using core::ExitCode;
using core::OptionType;

constexpr const char* kTool = "auv-sim";

core::ToolSpec make_spec() {
  core::ToolSpec s;
  s.name = kTool;
  s.purpose = "simulate a whole AUV mission from a scenario file: every sensor channel plus /truth/*";
  s.usage = "[options] SCENARIO.json -o OUT.auv";
  s.details =
      "The scenario (JSON, comments allowed; docs/tools/auv-sim.md) names the world (seabed, objects,\n"
      "structures, current), the vehicle and its mission plan, the sensors with their mountings and error\n"
      "models, the seed and the duration. The output holds every sensor's messages, the truth (/truth/pose at\n"
      "every sensor time, /truth/objects, /truth/seen/<sensor topic>, /truth/seabed, /truth/mesh) and the\n"
      "plan (/plan/mission). The same scenario, seed and options give the same bytes.";
  s.examples = {
      "auv-sim data-samples/scenarios/lawnmower_sidescan.json -o survey.auv",
      "auv-sim data-samples/scenarios/fls_transit.json --seed 7 --duration 120 -o transit.auv",
      "auv-sim data-samples/scenarios/lawnmower_sidescan.json --duration 300 --xtf sss.xtf -o survey.auv",
      "auv-sim --list-sensors",
      "auv-sim scenario.json --json -o out.auv | jq .messages",
  };
  s.min_inputs = 0;
  s.max_inputs = 1;
  auto& t = s.options;
  t.add({.key = "seed", .flag = "seed",
         .help = "random seed, an integer >= 0 (replaces the scenario's \"seed\")", .unit = "N"});
  t.add({.key = "duration", .flag = "duration", .type = OptionType::kDouble, .default_value = "0",
         .help = "simulated time (replaces the scenario's \"duration_s\"; 0: the scenario's, else until the "
                 "mission ends)",
         .unit = "S", .min = 0});
  t.add({.key = "start_time", .flag = "start-time",
         .help = "mission start, ISO 8601 UTC or ns since the epoch (replaces \"start_time\")", .unit = "TIME"});
  t.add({.key = "xtf", .flag = "xtf",
         .help = "also write the side-scan's pings as a native Triton XTF file, with true navigation", .unit = "FILE"});
  t.add({.key = "xtf_sensor", .flag = "xtf-sensor",
         .help = "the side-scan sensor --xtf writes (default: the scenario's first)", .unit = "NAME"});
  t.flag("list_sensors", "list-sensors", 0, "print the sensor types a scenario can use (with --json: as JSON) and exit");
  add_writer_options(t);
  return s;
}

}  // namespace

const core::ToolSpec& auv_sim_spec() {
  static const core::ToolSpec spec = make_spec();
  return spec;
}

ExitCode run_auv_sim(core::Invocation& inv) {
  if (inv.options.get_bool("list_sensors")) {
    if (inv.json) {
      nlohmann::ordered_json j = nlohmann::ordered_json::array();
      for (const auto& t : sim::sensor_types())
        j.push_back({{"type", t.type}, {"default_rate_hz", t.default_rate_hz}, {"summary", t.summary}});
      std::cout << j.dump(2) << "\n";
    } else {
      std::cout << "Sensor types (a scenario's sensors[].type; keys in docs/sim/):\n";
      for (const auto& t : sim::sensor_types()) {
        char rate[32];
        std::snprintf(rate, sizeof rate, "%g Hz", t.default_rate_hz);
        std::cout << "  " << t.type << std::string(t.type.size() < 12 ? 12 - t.type.size() : 1, ' ') << rate
                  << std::string(9 > std::strlen(rate) ? 9 - std::strlen(rate) : 1, ' ') << t.summary << "\n";
      }
    }
    return ExitCode::kSuccess;
  }
  if (inv.inputs.empty() || inv.inputs[0] == "-") {
    throw core::UsageError("no SCENARIO given (see --help; example scenarios are in data-samples/scenarios/)");
  }
  sim::ScenarioOverrides overrides;
  if (const std::string seed = inv.options.get_string("seed"); !seed.empty()) {
    if (seed.find_first_not_of("0123456789") != std::string::npos || seed.size() > 19) {
      throw core::UsageError("seed = " + seed + ", must be an integer >= 0");
    }
    overrides.seed = std::stoull(seed);
  }
  if (inv.options.get_double("duration") > 0) overrides.duration_s = inv.options.get_double("duration");
  const std::string start = inv.options.get_string("start_time");
  if (!start.empty()) overrides.start_time_ns = core::parse_time_ns(start);

  LogInput scenario_input(inv.inputs[0]);  // digested for the provenance
  const auto wall_start = std::chrono::steady_clock::now();
  auto simulator = sim::load_scenario(inv.inputs[0], overrides);

  LogOutput output(inv, writer_options(inv.options));
  {
    std::vector<std::byte> drain(1 << 16);
    while (scenario_input.source().read(drain.data(), drain.size()) > 0) {
    }
  }
  output.add_input(scenario_input.digest());
  auto progress = core::Progress::for_terminal("simulating", inv.quiet);
  sim::RunOptions run;
  run.progress = [&](double t_s, double total_s) {
    progress.update(static_cast<uint64_t>(t_s), static_cast<uint64_t>(total_s));
  };
  std::unique_ptr<core::ByteSink> xtf;
  if (const std::string path = inv.options.get_string("xtf"); !path.empty()) {
    if (path == inv.output) throw core::UsageError("--xtf " + path + " is also the -o output");
    xtf = core::open_file_sink(path);
    run.xtf = xtf.get();
    run.xtf_sensor = inv.options.get_string("xtf_sensor");
  }
  const sim::SimulationStats stats = simulator->run(output.writer(), run);
  progress.finish();

  // Only simulated figures go into the file's provenance: the output must not depend on the wall clock.
  core::RunSummary summary(kTool);
  summary.set("scenario", simulator->name());
  summary.set("seed", simulator->seed());
  summary.set("simulated_s", stats.simulated_s);
  summary.set("steps", stats.steps);
  summary.set("messages", stats.messages);
  summary.set("mission_complete", stats.mission_complete);
  summary.set("rms_cross_track_m", stats.rms_cross_track_m);
  summary.set("max_cross_track_m", stats.max_cross_track_m);
  if (xtf) summary.set("xtf_pings", stats.xtf_pings);
  output.finish(summary);
  if (xtf) xtf->commit();

  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  core::RunSummary shown = summary;
  shown.set("wall_s", wall_s);
  shown.set("real_time_factor", wall_s > 0 ? stats.simulated_s / wall_s : 0.0);
  nlohmann::ordered_json topics = nlohmann::ordered_json::object();
  for (const auto& [topic, n] : stats.messages_by_topic) topics[topic] = n;
  shown.set("topics", topics);
  return core::report(inv, shown, inv.output == "-");
}

int auv_sim_main(int argc, char** argv) { return core::run_tool(auv_sim_spec(), argc, argv, run_auv_sim); }

}  // namespace auvkit::tools
