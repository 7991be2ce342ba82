// Runs a VehicleSimulation to the end of its mission and records its tracking errors: what the
// controller-robustness tests and tools/tracking_plot measure.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <vector>

#include "sim/vehicle/vehicle_sim.h"

namespace auvkit::sim {

struct TrackingSample {
  double t_s = 0.0;
  double since_leg_start_s = 0.0;  // time on the current leg
  TrackingError error;
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();
};

struct TrackingTrial {
  std::vector<TrackingSample> samples;  // one per sample period
  bool completed = false;
  double end_time_s = 0.0;
};

// Steps until the mission completes or max_time_s, sampling every sample_period_s.
TrackingTrial run_tracking_trial(VehicleSimulation& sim, double max_time_s, double sample_period_s = 0.5);

struct TrackingStats {
  double cross_track_rms_m = 0.0;
  double cross_track_max_m = 0.0;
  double depth_rms_m = 0.0;
  double depth_max_m = 0.0;
  std::size_t samples = 0;
};

// Over survey-line samples with t in [from_s, to_s) that are at least acquire_s into their leg.
TrackingStats tracking_stats(const TrackingTrial& trial, double from_s, double to_s, double acquire_s);

// The robustness mission of docs/sim/vehicle.md: a 4-line, 200 m lawnmower at 1.5 m/s and 10 m depth in a
// 0.3 m/s cross current; at event_t_s the mass grows 30 %, the damping drops 40 %, the added mass grows
// 20 % and the current steps to [0.3, 0.4, 0] m/s. Returns {"vehicle": ..., "mission": ...}.
nlohmann::json robustness_scenario(bool adaptive, double event_t_s);
// Half the planned duration of that mission: the event time the tests and the plot use.
double robustness_event_t_s();
// The world of the robustness mission: no seabed or structure, a 0.3 m/s current to the east (across the
// north-south lines).
World robustness_world();

}  // namespace auvkit::sim
