#include "sim/vehicle/tracking_trial.h"

#include <algorithm>
#include <cmath>

namespace auvkit::sim {

TrackingTrial run_tracking_trial(VehicleSimulation& sim, double max_time_s, double sample_period_s) {
  TrackingTrial trial;
  const auto every = std::max<uint64_t>(1, static_cast<uint64_t>(std::llround(sample_period_s / sim.dt_s())));
  uint64_t step = 0;
  std::size_t leg = 0;
  double leg_start_s = 0.0;
  while (!sim.mission_complete() && sim.time_s() < max_time_s) {
    sim.step();
    ++step;
    const TrackingError e = sim.tracking_error();
    if (e.leg != leg) {
      leg = e.leg;
      leg_start_s = sim.time_s();
    }
    if (step % every == 0) {
      TrackingSample s;
      s.t_s = sim.time_s();
      s.since_leg_start_s = s.t_s - leg_start_s;
      s.error = e;
      s.p_m = sim.state().p_m;
      trial.samples.push_back(s);
    }
  }
  trial.completed = sim.mission_complete();
  trial.end_time_s = sim.time_s();
  return trial;
}

TrackingStats tracking_stats(const TrackingTrial& trial, double from_s, double to_s, double acquire_s) {
  TrackingStats st;
  double ct2 = 0.0, d2 = 0.0;
  for (const TrackingSample& s : trial.samples) {
    if (s.t_s < from_s || s.t_s >= to_s || !s.error.survey_line || s.since_leg_start_s < acquire_s) continue;
    ct2 += s.error.cross_track_m * s.error.cross_track_m;
    d2 += s.error.depth_error_m * s.error.depth_error_m;
    st.cross_track_max_m = std::max(st.cross_track_max_m, std::abs(s.error.cross_track_m));
    st.depth_max_m = std::max(st.depth_max_m, std::abs(s.error.depth_error_m));
    ++st.samples;
  }
  if (st.samples > 0) {
    st.cross_track_rms_m = std::sqrt(ct2 / static_cast<double>(st.samples));
    st.depth_rms_m = std::sqrt(d2 / static_cast<double>(st.samples));
  }
  return st;
}

nlohmann::json robustness_scenario(bool adaptive, double event_t_s) {
  nlohmann::json s;
  s["vehicle"] = {
      {"preset", "girona500"},
      {"control", {{"adaptive", adaptive}}},
      {"events",
       nlohmann::json::array({{{"t_s", event_t_s},
                               {"mass_scale", 1.3},
                               {"damping_scale", 0.6},
                               {"added_mass_scale", 1.2},
                               {"current_mps", {0.3, 0.4, 0.0}}}})},
  };
  s["mission"] = {{"type", "lawnmower"},  {"origin_m", {0.0, 0.0}}, {"heading_deg", 0.0},
                  {"line_length_m", 200.0}, {"line_spacing_m", 20.0}, {"line_count", 4},
                  {"speed_mps", 1.5},     {"depth_m", 10.0}};
  return s;
}

double robustness_event_t_s() {
  nlohmann::json s = robustness_scenario(true, 0.0);
  Config v(s["vehicle"], "robustness", "vehicle"), m(s["mission"], "robustness", "mission");
  const World world = robustness_world();
  return std::round(VehicleSimulation(v, m, world).planned_duration_s() / 2.0);
}

World robustness_world() {
  World w;
  w.current_mps = {0.0, 0.3, 0.0};
  return w;
}

}  // namespace auvkit::sim
