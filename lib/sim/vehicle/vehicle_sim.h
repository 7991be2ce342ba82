// The vehicle part of auv-sim: the plan from the scenario's "mission", the plant, thrusters, thrust
// allocation, guidance and adaptive control from its "vehicle", stepped at a fixed rate (default 100 Hz:
// guidance, control and allocation once per step, the plant by one RK4 step). Deterministic: no noise, no
// clock; the same scenario gives the same trajectory bit for bit.
//
//   VehicleSimulation vehicle(scenario.child("vehicle"), scenario.child("mission"), world);
//   while (!vehicle.mission_complete()) { vehicle.step(); ... vehicle.truth(start_ns) ... }
//
// Events ("vehicle"."events") change the plant at their time (mass, added mass, damping, buoyancy,
// current); the controller keeps its nominal model and is not told. The vehicle starts at rest at the
// first waypoint (at its depth, or the seabed depth minus the altitude), heading along the first leg (or at
// the first waypoint's held heading).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <optional>
#include <vector>

#include "sim/config.h"
#include "sim/vehicle/control.h"
#include "sim/vehicle/mission.h"
#include "sim/vehicle/vehicle_model.h"
#include "sim/vehicle_truth.h"
#include "sim/world.h"

namespace auvkit::sim {

// A change of the plant at t_s: scales relative to the nominal (scenario) vehicle; a key left out keeps
// the value the previous event set.
struct VehicleEvent {
  double t_s = 0.0;
  std::optional<double> mass_scale;        // mass and inertia (and weight and displacement: W/B kept)
  std::optional<double> added_mass_scale;
  std::optional<double> damping_scale;     // linear and quadratic
  std::optional<double> net_buoyancy_n;    // B - W, absolute
  std::optional<Eigen::Vector3d> current_mps;  // world NED, replaces the current
};

// Reads "events" (sorted by t_s).
std::vector<VehicleEvent> read_vehicle_events(Config& vehicle);

class VehicleSimulation {
 public:
  // vehicle: the scenario's "vehicle" object; mission: its "mission" object. Calls finish() on both.
  VehicleSimulation(Config& vehicle, Config& mission, const World& world);

  double dt_s() const { return dt_s_; }
  void step();  // guidance, control, allocation, thrusters, plant
  double time_s() const { return static_cast<double>(steps_) * dt_s_; }
  VehicleTruth truth(uint64_t mission_start_ns) const;
  Eigen::Vector3d current_world_mps() const { return current_world_mps_; }
  bool mission_complete() const { return guidance_.complete(); }
  double planned_duration_s() const { return plan_duration_s(plan_.waypoints); }
  const std::vector<PlanWaypoint>& plan() const { return plan_.waypoints; }
  const std::string& mission_type() const { return plan_.type; }
  // As computed by the last step's guidance (before the first step: zero).
  TrackingError tracking_error() const { return error_; }

  // For tests and tools.
  const PlantState& state() const { return state_; }
  const HydroParams& plant_hydro() const { return plant_.hydro(); }
  const Eigen::VectorXd& thrust_n() const { return thrusters_.thrust_n(); }
  const AdaptiveController& controller() const { return controller_; }

 private:
  void apply_events();

  MissionPlan plan_;
  VehicleModel model_;  // nominal
  ControlGains gains_;
  std::vector<VehicleEvent> events_;
  std::size_t next_event_ = 0;
  const World& world_;
  double dt_s_;
  Plant plant_;
  ThrustAllocator allocator_;
  ThrusterBank thrusters_;
  AdaptiveController controller_;
  Guidance guidance_;
  PlantState state_;
  Eigen::Vector3d current_world_mps_;
  Vector6d tau_applied_ = Vector6d::Zero();
  TrackingError error_;
  uint64_t steps_ = 0;
};

}  // namespace auvkit::sim
