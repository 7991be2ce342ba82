#include "sim/vehicle/vehicle_sim.h"

#include <algorithm>
#include <cmath>

#include "geo/rotation.h"

namespace auvkit::sim {

std::vector<VehicleEvent> read_vehicle_events(Config& vehicle) {
  std::vector<VehicleEvent> events;
  constexpr NumberRule kScale{.min = 0.0, .min_exclusive = true};
  for (Config& c : vehicle.children("events")) {
    VehicleEvent e;
    e.t_s = c.number("t_s", {.min = 0.0});
    if (c.has("mass_scale")) e.mass_scale = c.number("mass_scale", kScale);
    if (c.has("added_mass_scale")) e.added_mass_scale = c.number("added_mass_scale", kScale);
    if (c.has("damping_scale")) e.damping_scale = c.number("damping_scale", kScale);
    if (c.has("net_buoyancy_n")) e.net_buoyancy_n = c.number("net_buoyancy_n");
    if (c.has("current_mps")) e.current_mps = c.vector3("current_mps", Eigen::Vector3d::Zero());
    c.finish();
    events.push_back(e);
  }
  std::stable_sort(events.begin(), events.end(), [](const VehicleEvent& a, const VehicleEvent& b) { return a.t_s < b.t_s; });
  return events;
}

namespace {

// Allocation priorities when the thrust runs out (relative to each DOF's capacity): depth and heading
// first, then pitch, sway, surge; roll has no actuator on the preset (a tiny weight keeps it out).
const Vector6d kDofPriorities = (Vector6d() << 1.0, 3.0, 100.0, 0.01, 30.0, 100.0).finished();

MissionPlan read_plan(Config& mission, const World& world) { return build_mission_plan(mission, world); }

VehicleModel read_model(Config& vehicle) { return read_vehicle_model(vehicle); }

ControlGains read_gains(Config& vehicle) {
  std::optional<Config> c = vehicle.optional_child("control");
  if (!c) return ControlGains{};
  return read_control_gains(*c);
}

}  // namespace

VehicleSimulation::VehicleSimulation(Config& vehicle, Config& mission, const World& world)
    : plan_(read_plan(mission, world)),
      model_(read_model(vehicle)),
      gains_(read_gains(vehicle)),
      events_(read_vehicle_events(vehicle)),
      world_(world),
      dt_s_(1.0 / model_.rate_hz),
      plant_(model_.hydro),
      allocator_(model_.thrusters, kDofPriorities),
      thrusters_(model_.thrusters),
      controller_(model_.hydro, gains_),
      guidance_(plan_.waypoints, gains_),
      current_world_mps_(world.current_mps) {
  vehicle.finish();
  const PlanWaypoint& first = plan_.waypoints.front();
  state_.p_m = first.position_m;
  if (first.altitude_mode())
    state_.p_m.z() = std::max(0.0, world.seabed.depth_at(first.position_m.x(), first.position_m.y()) - first.altitude_m);
  state_.q = geo::from_roll_pitch_yaw(0.0, 0.0, first.yaw_rad);
}

void VehicleSimulation::apply_events() {
  bool changed = false;
  while (next_event_ < events_.size() && events_[next_event_].t_s <= time_s() + 1e-9) {
    changed = true;
    ++next_event_;
  }
  if (!changed) return;
  // The plant is the nominal one with the latest value of each change applied.
  double mass = 1.0, added = 1.0, damping = 1.0;
  std::optional<double> net;
  for (std::size_t i = 0; i < next_event_; ++i) {
    const VehicleEvent& e = events_[i];
    if (e.mass_scale) mass = *e.mass_scale;
    if (e.added_mass_scale) added = *e.added_mass_scale;
    if (e.damping_scale) damping = *e.damping_scale;
    if (e.net_buoyancy_n) net = *e.net_buoyancy_n;
    if (e.current_mps) current_world_mps_ = *e.current_mps;
  }
  HydroParams h = model_.hydro;
  h.mass_kg *= mass;
  h.inertia_kgm2 *= mass;
  h.net_buoyancy_n = net ? *net : h.net_buoyancy_n * mass;
  h.added_mass *= added;
  h.damping_linear *= damping;
  h.damping_quadratic *= damping;
  plant_.set_hydro(h);
}

void VehicleSimulation::step() {
  apply_events();
  const GuidanceOutput g = guidance_.update(state_, world_, dt_s_);
  error_ = g.error;
  const Vector6d tau = controller_.compute(state_, g.nu_ref, g.active, dt_s_);
  const Eigen::VectorXd f_cmd = allocator_.allocate(tau);
  controller_.applied(allocator_.wrench(f_cmd), dt_s_);
  thrusters_.update(f_cmd, dt_s_);
  tau_applied_ = allocator_.wrench(thrusters_.thrust_n());
  plant_.step(state_, tau_applied_, current_world_mps_, dt_s_);
  ++steps_;
}

VehicleTruth VehicleSimulation::truth(uint64_t mission_start_ns) const {
  VehicleTruth t;
  t.t_s = time_s();
  t.stamp_ns = mission_start_ns + static_cast<uint64_t>(std::llround(t.t_s * 1e9));
  t.T_world_body.q = state_.q;
  t.T_world_body.p_m = state_.p_m;
  t.velocity_body_mps = state_.nu.head<3>();
  t.angular_velocity_body_radps = state_.nu.tail<3>();
  // a_world = d/dt (R v) = R (v' + omega x v)
  const PlantDerivative d = plant_.derivative(state_, tau_applied_, current_world_mps_);
  t.acceleration_world_mps2 =
      state_.q * (d.nu_dot.head<3>() + t.angular_velocity_body_radps.cross(t.velocity_body_mps));
  t.current_world_mps = current_world_mps_;
  return t;
}

}  // namespace auvkit::sim
