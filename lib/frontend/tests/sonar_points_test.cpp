// Sonar features onto the local plane. Expected values by construction: a point placed on the plane is
// turned into the range and bearing a sonar would measure (dropping its elevation), and projecting those
// must give the point back; plus hand-computed level cases.
#include "frontend/sonar_points.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::frontend {
namespace {

geo::SensorMounting tilted_sonar(double tilt_down_rad) {
  geo::SensorMounting m;
  m.sensor = "fls";
  m.lever_arm_body_m = {0.5, 0.1, 0.2};
  m.q_body_sensor = geo::from_roll_pitch_yaw(0, -tilt_down_rad, 0);  // pitch nose-down = look down
  return m;
}

// Level vehicle, sonar at the body origin looking forward, seabed 3 m below: a return at range 5 m on
// the boresight has elevation asin(3/5) = 36.87 deg, so it is off the plane with the default 20 deg
// aperture, and on it at 4 m forward with a 40 deg aperture (the 3-4-5 triangle).
TEST(SonarPoints, LevelThreeFourFiveTriangle) {
  geo::SensorMounting m;
  PlaneProjectionOptions o;
  EXPECT_FALSE(project_to_plane(5, 0, 0, 0, m, LocalPlane::seabed(3), o));
  o.max_abs_elevation_rad = geo::deg_to_rad(40);
  const auto p = project_to_plane(5, 0, 0, 0, m, LocalPlane::seabed(3), o);
  ASSERT_TRUE(p);
  EXPECT_NEAR(p->x(), 4.0, 1e-9);
  EXPECT_NEAR(p->y(), 0.0, 1e-9);
  // The hull 3 m above: the same ground distance, elevation up (phi < 0).
  const auto q = project_to_plane(5, 0.3, 0, 0, m, LocalPlane::hull(3), o);
  ASSERT_TRUE(q);
  EXPECT_NEAR(q->norm(), 4.0, 1e-9);
  EXPECT_NEAR(std::atan2(q->y(), q->x()), 0.3, 1e-9);
  // Closer than the plane: no elevation reaches it.
  EXPECT_FALSE(project_to_plane(2.5, 0, 0, 0, m, LocalPlane::seabed(3), o));
}

// Round trip through a tilted sonar on a rolled and pitched vehicle: points on the seabed in the level
// frame -> sonar frame -> (range, bearing) -> back onto the plane.
TEST(SonarPoints, RoundTripThroughTiltedSonarAndAttitude) {
  const geo::SensorMounting m = tilted_sonar(geo::deg_to_rad(25));
  const double roll = 0.05, pitch = -0.08, altitude = 4.0;
  const Eigen::Matrix3d R_level_body = geo::from_roll_pitch_yaw(roll, pitch, 0).toRotationMatrix();
  const Eigen::Matrix3d R_level_sonar = R_level_body * m.q_body_sensor.toRotationMatrix();
  const Eigen::Vector3d o = R_level_body * m.lever_arm_body_m;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> ux(5, 14), uy(-4, 4);
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector3d p_level(ux(rng), uy(rng), altitude);
    const Eigen::Vector3d p_sonar = R_level_sonar.transpose() * (p_level - o);
    const double range = p_sonar.norm();
    const double bearing = std::atan2(p_sonar.y(), p_sonar.x());
    const double elevation = std::asin(p_sonar.z() / range);
    const auto p = project_to_plane(range, bearing, roll, pitch, m, LocalPlane::seabed(altitude), {});
    if (std::abs(elevation) > 0.35) {
      EXPECT_FALSE(p) << "elevation " << elevation << " is outside the aperture";
      continue;
    }
    ASSERT_TRUE(p) << "elevation " << elevation;
    EXPECT_NEAR(p->x(), p_level.x(), 1e-9);
    EXPECT_NEAR(p->y(), p_level.y(), 1e-9);
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

TEST(SonarPoints, FeaturesUseThePolarGeometryAndCountOffPlanePoints) {
  geo::SensorMounting m;
  const std::vector<double> beams{-0.2, 0.0, 0.2};
  const detect::PolarGeometry g{1.0, 0.1, beams};  // row r at 1 + 0.1 r m
  // Row 40 -> 5 m, column 1 -> bearing 0; row 5 -> 1.5 m (nearer than the plane: off it).
  const std::vector<detect::FeaturePoint> features{{40, 1, 0.5f}, {5, 1, 0.5f}, {40, 2, 0.5f}};
  PlaneProjectionOptions o;
  o.max_abs_elevation_rad = geo::deg_to_rad(40);
  std::vector<Eigen::Vector2d> out;
  const auto stats = features_to_plane(features, g, 0, 0, m, LocalPlane::seabed(3), o, out);
  EXPECT_EQ(stats.projected, 2);
  EXPECT_EQ(stats.off_plane, 1);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_NEAR(out[0].x(), 4.0, 1e-9);
  EXPECT_NEAR(std::atan2(out[1].y(), out[1].x()), 0.2, 1e-9);
}

TEST(SonarPoints, BadInputIsAUsageError) {
  geo::SensorMounting m;
  PlaneProjectionOptions o;
  o.max_abs_elevation_rad = 2;
  EXPECT_EQ(*o.check(), "sonar_points.max_abs_elevation_rad = 2, must be in (0, pi/2)");
  EXPECT_THROW(project_to_plane(5, 0, 0, 0, m, LocalPlane::seabed(3), o), core::UsageError);
  EXPECT_THROW(project_to_plane(-1, 0, 0, 0, m, LocalPlane::seabed(3), {}), core::UsageError);
  EXPECT_THROW(project_to_plane(5, 0, 0, 0, m, LocalPlane::seabed(0), {}), core::UsageError);
  EXPECT_EQ(PlaneProjectionOptions{}.check(), std::nullopt);
}

}  // namespace
}  // namespace auvkit::frontend
