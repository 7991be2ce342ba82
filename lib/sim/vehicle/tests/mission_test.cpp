#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "sim/vehicle/vehicle_sim.h"

namespace auvkit::sim {
namespace {

MissionPlan plan_of(const nlohmann::json& mission, const World& world = {}) {
  Config m(mission, "test.json", "mission");
  return build_mission_plan(m, world);
}

TEST(MissionPlan, LawnmowerAlternatesLinesToStarboard) {
  const MissionPlan p = plan_of({{"type", "lawnmower"}, {"line_length_m", 100.0}, {"line_spacing_m", 20.0},
                                 {"line_count", 3}, {"speed_mps", 1.5}, {"depth_m", 12.0}});
  ASSERT_EQ(p.waypoints.size(), 6u);
  const double expected[6][2] = {{0, 0}, {100, 0}, {100, 20}, {0, 20}, {0, 40}, {100, 40}};
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(p.waypoints[i].position_m.x(), expected[i][0], 1e-9);
    EXPECT_NEAR(p.waypoints[i].position_m.y(), expected[i][1], 1e-9);
    EXPECT_EQ(p.waypoints[i].position_m.z(), 12.0);
    EXPECT_EQ(p.waypoints[i].kind, i % 2 == 0 ? WaypointKind::kLineStart : WaypointKind::kLineEnd);
    EXPECT_FALSE(p.waypoints[i].hold_yaw);
  }
  EXPECT_NEAR(p.waypoints[0].yaw_rad, 0.0, 1e-12);
  EXPECT_NEAR(p.waypoints[2].yaw_rad, M_PI / 2, 1e-12);  // the turn leg runs east
  EXPECT_NEAR(std::abs(p.waypoints[3].yaw_rad), M_PI, 1e-12);
  EXPECT_NEAR(plan_length_m(p.waypoints), 340.0, 1e-9);
  EXPECT_NEAR(plan_duration_s(p.waypoints), 340.0 / 1.5, 1e-9);
}

TEST(MissionPlan, BoxIsAClosedClockwiseRectanglePerDepth) {
  const MissionPlan p = plan_of({{"type", "box"}, {"center_m", {0.0, 0.0}}, {"length_m", 20.0}, {"width_m", 10.0},
                                 {"depths_m", {5.0, 8.0}}});
  ASSERT_EQ(p.waypoints.size(), 10u);
  const double corners[5][2] = {{-10, -5}, {10, -5}, {10, 5}, {-10, 5}, {-10, -5}};
  for (int d = 0; d < 2; ++d)
    for (int k = 0; k < 5; ++k) {
      const PlanWaypoint& w = p.waypoints[static_cast<std::size_t>(5 * d + k)];
      EXPECT_NEAR(w.position_m.x(), corners[k][0], 1e-9);
      EXPECT_NEAR(w.position_m.y(), corners[k][1], 1e-9);
      EXPECT_EQ(w.position_m.z(), d == 0 ? 5.0 : 8.0);
    }
  EXPECT_NEAR(plan_length_m(p.waypoints), 2 * 60.0 + 3.0, 1e-9);
}

TEST(MissionPlan, WaypointsTakeArraysAndObjectsWithHeldHeadings) {
  const MissionPlan p = plan_of(
      {{"type", "waypoints"},
       {"speed_mps", 0.8},
       {"waypoints", {{0.0, 0.0, 5.0}, {{"position_m", {10.0, 0.0, 5.0}}, {"speed_mps", 0.3}, {"heading_deg", 90.0}}}}});
  ASSERT_EQ(p.waypoints.size(), 2u);
  EXPECT_EQ(p.waypoints[0].speed_mps, 0.8);
  EXPECT_EQ(p.waypoints[1].speed_mps, 0.3);
  EXPECT_TRUE(p.waypoints[1].hold_yaw);
  EXPECT_NEAR(p.waypoints[1].yaw_rad, M_PI / 2, 1e-12);
  EXPECT_NEAR(p.waypoints[0].yaw_rad, 0.0, 1e-12);  // along the first leg
}

TEST(MissionPlan, HullStripsSitAtTheStandoffFacingTheHull) {
  World world;
  Structure s;
  s.name = "barge";
  // Box 30 m along north (5..35), 8 m wide (-4..4), 7 m tall (-1..6).
  for (int i = 0; i < 8; ++i)
    s.mesh.vertices_m.push_back({(i & 1) ? 35.0 : 5.0, (i & 2) ? 4.0 : -4.0, (i & 4) ? 6.0 : -1.0});
  s.mesh.triangles = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                      {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  world.structures.push_back(s);
  const MissionPlan p = plan_of({{"type", "hull_strips"}, {"structure", "barge"}, {"standoff_m", 1.5},
                                 {"depths_m", {2.0, 4.0}}, {"side", "port"}, {"spacing_m", 3.0}},
                                world);
  ASSERT_EQ(p.waypoints.size(), 22u);  // 2 strips of 11 points (30 m / 3 m + 1)
  for (const PlanWaypoint& w : p.waypoints) {
    EXPECT_NEAR(w.position_m.y(), -5.5, 1e-9);  // port = west of the north-pointing axis, 4 + 1.5 m
    EXPECT_NEAR(w.yaw_rad, M_PI / 2, 1e-9);     // bow east, at the hull
    EXPECT_TRUE(w.hold_yaw);
  }
  EXPECT_EQ(p.waypoints.front().kind, WaypointKind::kLineStart);
  EXPECT_EQ(p.waypoints[1].kind, WaypointKind::kHullRelative);
  EXPECT_EQ(p.waypoints[10].kind, WaypointKind::kLineEnd);
  EXPECT_NEAR(p.waypoints[0].position_m.x(), 5.0, 1e-9);
  EXPECT_NEAR(p.waypoints[10].position_m.x(), 35.0, 1e-9);
  EXPECT_NEAR(p.waypoints[11].position_m.x(), 35.0, 1e-9);  // serpentine: the second strip comes back
  EXPECT_EQ(p.waypoints[11].position_m.z(), 4.0);
}

void expect_error_mentions(const nlohmann::json& vehicle, const nlohmann::json& mission, const std::string& text,
                           const World& world = {}) {
  Config v(vehicle, "scenario.json", "vehicle"), m(mission, "scenario.json", "mission");
  try {
    VehicleSimulation sim(v, m, world);
    ADD_FAILURE() << "no error, expected one mentioning " << text;
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
  }
}

TEST(MissionPlan, ScenarioErrorsNameTheKey) {
  const nlohmann::json lawn = {{"type", "lawnmower"}};
  expect_error_mentions({{"mass_kgg", 100}}, lawn, "mass_kgg");
  expect_error_mentions({{"events", {{{"t_s", 5}, {"mass_scale", -1}}}}}, lawn, "vehicle.events[0].mass_scale");
  expect_error_mentions({{"damping_linear", {1, 2, 3}}}, lawn, "damping_linear");
  expect_error_mentions({{"control", {{"adaptiv", false}}}}, lawn, "adaptiv");
  expect_error_mentions(nlohmann::json::object(), {{"type", "lawnmower"}, {"line_count", 0}}, "mission.line_count");
  expect_error_mentions(nlohmann::json::object(), {{"type", "lawnmower"}, {"altitude_m", 5}}, "seabed");
  World world;
  world.structures.push_back({"stern", {}, 0.8f});
  expect_error_mentions(nlohmann::json::object(), {{"type", "hull_strips"}, {"structure", "hull"}, {"depths_m", {2}}},
                        "no structure named \"hull\" in the world (it has: stern)", world);
}

}  // namespace
}  // namespace auvkit::sim
