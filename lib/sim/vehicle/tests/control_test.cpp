// Closed-loop behaviour: guidance, adaptive control and the plant together.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "eval/mesh_tree.h"
#include "geo/rotation.h"
#include "sim/vehicle/tracking_trial.h"
#include "sim/vehicle/vehicle_sim.h"

namespace auvkit::sim {
namespace {

struct RunResult {
  TrackingTrial trial;
  PlantState final_state;
};

RunResult run(const nlohmann::json& vehicle, const nlohmann::json& mission, const World& world, double max_s = 3000.0,
        double period_s = 0.5) {
  Config v(vehicle, "test.json", "vehicle"), m(mission, "test.json", "mission");
  VehicleSimulation sim(v, m, world);
  RunResult r;
  r.trial = run_tracking_trial(sim, max_s, period_s);
  r.final_state = sim.state();
  return r;
}

TEST(Control, LawnmowerInACrossCurrentKeepsCrossTrackBelowOneMetreRms) {
  World world;
  world.current_mps = {0.0, 0.3, 0.0};  // across the north-south lines
  const nlohmann::json mission = {{"type", "lawnmower"}, {"line_length_m", 150.0}, {"line_spacing_m", 20.0},
                                  {"line_count", 3},      {"speed_mps", 1.5},      {"depth_m", 15.0}};
  const RunResult r = run({{"preset", "girona500"}}, mission, world);
  ASSERT_TRUE(r.trial.completed);
  const TrackingStats st = tracking_stats(r.trial, 0.0, 1e9, 20.0);  // 20 s (30 m) acquisition per line
  EXPECT_GT(st.samples, 400u);
  EXPECT_LT(st.cross_track_rms_m, 1.0);
  EXPECT_LT(st.depth_max_m, 0.1);
  // ILOS: the last 50 s of each line have no steady offset left (plain LOS would keep about
  // Delta tan(crab) = 8 m * 0.3 / 1.5 = 1.6 m).
  double late_max = 0.0;
  for (const TrackingSample& s : r.trial.samples)
    if (s.error.survey_line && s.error.along_track_remaining_m < 75.0 && s.error.along_track_remaining_m > 5.0)
      late_max = std::max(late_max, std::abs(s.error.cross_track_m));
  EXPECT_LT(late_max, 0.3);
}

// The ROBUSTNESS case of docs/sim/vehicle.md: at mid-mission the mass grows 30 %, the damping drops 40 %,
// the added mass grows 20 % and the current steps from [0, 0.3, 0] to [0.3, 0.4, 0] m/s.
TEST(Control, PlantChangeMidMissionKeepsErrorsBoundedAndAdaptationBeatsFixedGains) {
  const double event_t = robustness_event_t_s();
  const World world = robustness_world();
  const nlohmann::json a = robustness_scenario(true, event_t);
  const nlohmann::json f = robustness_scenario(false, event_t);
  const RunResult adaptive = run(a["vehicle"], a["mission"], world);
  const RunResult fixed = run(f["vehicle"], f["mission"], world);
  ASSERT_TRUE(adaptive.trial.completed);
  ASSERT_TRUE(fixed.trial.completed);
  const TrackingStats before = tracking_stats(adaptive.trial, 0.0, event_t, 20.0);
  const TrackingStats after = tracking_stats(adaptive.trial, event_t, 1e9, 20.0);
  const TrackingStats fixed_after = tracking_stats(fixed.trial, event_t, 1e9, 20.0);
  // Bounds (measured 0.49 m rms / 1.6 m max cross-track, 6 mm max depth error after the event).
  EXPECT_LT(before.cross_track_rms_m, 1.0);
  EXPECT_LT(after.cross_track_rms_m, 1.0);
  EXPECT_LT(after.cross_track_max_m, 2.5);
  EXPECT_LT(after.depth_max_m, 0.05);
  // Without adaptation (fixed-gain PID on the nominal model) the same run is measurably worse
  // (measured 0.68 m rms / 2.3 m max cross-track, 80 mm max depth error, 690 s instead of 563 s).
  EXPECT_GT(fixed_after.cross_track_rms_m, 1.2 * after.cross_track_rms_m);
  EXPECT_GT(fixed_after.depth_max_m, 5.0 * after.depth_max_m);
  EXPECT_GT(fixed.trial.end_time_s, adaptive.trial.end_time_s + 60.0);
}

TEST(Control, AltitudeModeFollowsASlopingSeabed) {
  World world;
  Seabed& s = world.seabed;
  s.origin_north_m = -50.0;
  s.origin_east_m = -50.0;
  s.cell_m = 10.0;
  s.rows = 20;
  s.columns = 30;
  s.depth_m.resize(s.rows * s.columns);
  for (std::size_t r = 0; r < s.rows; ++r)
    for (std::size_t c = 0; c < s.columns; ++c)
      s.depth_m[s.index(r, c)] = static_cast<float>(20.0 + 0.05 * (s.origin_north_m + 10.0 * c));  // 5 % slope
  s.backscatter.assign(s.depth_m.size(), 0.5f);
  const nlohmann::json mission = {{"type", "lawnmower"}, {"line_length_m", 150.0}, {"line_count", 2},
                                  {"line_spacing_m", 20.0}, {"altitude_m", 5.0}};
  const nlohmann::json vj = nlohmann::json::object();
  Config v(vj, "t", "vehicle");
  Config m(mission, "t", "mission");
  VehicleSimulation sim(v, m, world);
  EXPECT_NEAR(sim.state().p_m.z(), 15.0, 1e-9);  // starts at seabed 20 m - 5 m
  double worst = 0.0;
  while (!sim.mission_complete() && sim.time_s() < 1000.0) {
    sim.step();
    const Eigen::Vector3d p = sim.state().p_m;
    if (sim.time_s() > 20.0) worst = std::max(worst, std::abs(s.depth_at(p.x(), p.y()) - p.z() - 5.0));
  }
  EXPECT_TRUE(sim.mission_complete());
  EXPECT_LT(worst, 0.3);  // the 5 m lookahead keeps the 7.5 cm/s climb inside 0.3 m
}

// A barge-like box: 30 m along north, 8 m wide, from 1 m above the surface to 6 m draft.
TriangleMesh box_mesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  TriangleMesh m;
  for (int i = 0; i < 8; ++i)
    m.vertices_m.push_back({(i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()});
  m.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                 {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  return m;
}

World barge_world() {
  World w;
  Structure s;
  s.name = "barge";
  s.mesh = box_mesh({5.0, -4.0, -1.0}, {35.0, 4.0, 6.0});
  w.structures.push_back(s);
  w.current_mps = {0.1, 0.1, 0.0};
  return w;
}

TEST(Control, HullStripsOnABoxKeepTheStandoffWithinThirtyCentimetres) {
  const World world = barge_world();
  const nlohmann::json mission = {{"type", "hull_strips"}, {"structure", "barge"}, {"standoff_m", 1.5},
                                  {"depths_m", {1.5, 3.0, 4.5}}, {"side", "both"}, {"spacing_m", 2.0}};
  const nlohmann::json vj = nlohmann::json::object();
  Config v(vj, "t", "vehicle");
  Config m(mission, "t", "mission");
  VehicleSimulation sim(v, m, world);
  const eval::MeshTree tree(world.structures[0].mesh);
  double worst_standoff = 0.0, worst_heading = 0.0;
  std::size_t checked = 0;
  while (!sim.mission_complete() && sim.time_s() < 2000.0) {
    sim.step();
    const TrackingError e = sim.tracking_error();
    if (!e.survey_line) continue;  // strips only (not the transit around the bow)
    const Eigen::Vector3d p = sim.state().p_m;
    worst_standoff = std::max(worst_standoff, std::abs(tree.nearest(p).distance_m - 1.5));
    // Facing the hull: the bow points at the side (east on the west side, west on the east side).
    const double yaw = geo::roll_pitch_yaw(sim.state().q).yaw_rad;
    const double facing = p.y() < 0.0 ? M_PI / 2 : -M_PI / 2;
    if (p.x() > 6.0 && p.x() < 34.0) worst_heading = std::max(worst_heading, std::abs(geo::angle_diff(yaw, facing)));
    ++checked;
  }
  EXPECT_TRUE(sim.mission_complete());
  EXPECT_GT(checked, 10000u);
  EXPECT_LT(worst_standoff, 0.3);
  EXPECT_LT(worst_heading, geo::deg_to_rad(10.0));
}

TEST(Control, SameScenarioGivesTheSameTrajectoryBitForBit) {
  const double event_t = 60.0;
  const World world = robustness_world();
  const nlohmann::json s = robustness_scenario(true, event_t);
  const RunResult a = run(s["vehicle"], s["mission"], world, 120.0);
  const RunResult b = run(s["vehicle"], s["mission"], world, 120.0);
  EXPECT_EQ(a.final_state.p_m, b.final_state.p_m);
  EXPECT_EQ(a.final_state.nu, b.final_state.nu);
  EXPECT_EQ(a.final_state.q.coeffs(), b.final_state.q.coeffs());
}

TEST(Control, EventsChangeThePlantAndTheCurrentAtTheirTime) {
  World world;
  const nlohmann::json vehicle = {
      {"events", {{{"t_s", 1.0}, {"mass_scale", 1.5}, {"current_mps", {0.2, 0.0, 0.0}}},
                  {{"t_s", 2.0}, {"damping_scale", 0.5}}}}};
  const nlohmann::json mission = {{"type", "lawnmower"}};
  Config v(vehicle, "t", "vehicle"), m(mission, "t", "mission");
  VehicleSimulation sim(v, m, world);
  const double mass0 = sim.plant_hydro().mass_kg;
  while (sim.time_s() < 1.5) sim.step();
  EXPECT_DOUBLE_EQ(sim.plant_hydro().mass_kg, 1.5 * mass0);
  EXPECT_EQ(sim.current_world_mps(), Eigen::Vector3d(0.2, 0.0, 0.0));
  EXPECT_DOUBLE_EQ(sim.plant_hydro().damping_linear[0], 20.0);
  while (sim.time_s() < 2.5) sim.step();
  EXPECT_DOUBLE_EQ(sim.plant_hydro().mass_kg, 1.5 * mass0);  // kept from the first event
  EXPECT_DOUBLE_EQ(sim.plant_hydro().damping_linear[0], 10.0);
  const VehicleTruth t = sim.truth(1'000'000'000ULL);
  EXPECT_EQ(t.stamp_ns, 1'000'000'000ULL + static_cast<uint64_t>(std::llround(sim.time_s() * 1e9)));
  EXPECT_EQ(t.current_world_mps, Eigen::Vector3d(0.2, 0.0, 0.0));
}

}  // namespace
}  // namespace auvkit::sim
