#include "geo/mounting.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "geo/rotation.h"
#include "geo/tests/test_support.h"

namespace auvkit::geo {
namespace {

constexpr double kPi = std::numbers::pi;

void expect_vector_near(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, double tol = 1e-9) {
  EXPECT_LT((actual - expected).norm(), tol)
      << "actual " << actual.transpose() << ", expected " << expected.transpose();
}

// A starboard side-scan transducer 1 m forward of and 0.5 m below the body origin, its x axis pointing
// to starboard and tilted 30 deg down.
SensorMounting starboard_sonar() {
  return {"sss_stbd", {1.0, 0.0, 0.5}, from_roll_pitch_yaw(0, deg_to_rad(-30), deg_to_rad(90))};
}

TEST(SensorMounting, MapsSensorPointsThroughLeverArmAndRotation) {
  const SensorMounting m = starboard_sonar();
  const Eigen::Vector3d p_sensor(10, 0, 0);  // 10 m along the sensor's axis
  const double c = std::cos(deg_to_rad(30)), s = std::sin(deg_to_rad(30));
  expect_vector_near(m.T_body_sensor() * p_sensor, {1.0, 10 * c, 0.5 + 10 * s});

  // Heading north at (100, 200, 30): starboard is east.
  const Pose3 north{from_roll_pitch_yaw(0, 0, 0), {100, 200, 30}};
  expect_vector_near(sensor_point_to_world(north, m, p_sensor), {101, 200 + 10 * c, 35.5});
  // Heading east: forward is east and starboard is south.
  const Pose3 east{from_roll_pitch_yaw(0, 0, kPi / 2), {100, 200, 30}};
  expect_vector_near(sensor_point_to_world(east, m, p_sensor), {100 - 10 * c, 201, 35.5});
  // Rolled 60 deg to starboard, the beam (already 30 deg down) points straight down.
  const Pose3 rolled{from_roll_pitch_yaw(deg_to_rad(60), 0, 0), {0, 0, 0}};
  const Eigen::Vector3d beam = sensor_pose(rolled, m).rotate({1, 0, 0});
  expect_vector_near(beam, {0, 0, 1});
}

TEST(SensorMounting, SensorPoseComposesVehicleAndMounting) {
  const SensorMounting m = starboard_sonar();
  const Pose3 T_world_body{from_roll_pitch_yaw(0.1, -0.05, 2.0), {5, -7, 40}};
  const Pose3 T_world_sensor = sensor_pose(T_world_body, m);
  // The sensor origin is the lever arm carried into the world.
  expect_vector_near(T_world_sensor.p_m, T_world_body * m.lever_arm_body_m);
  EXPECT_LT(T_world_sensor.q.angularDistance(T_world_body.q * m.q_body_sensor), 1e-12);
  // Undoing the vehicle pose gives back the mounting.
  EXPECT_TRUE(is_approx(relative(T_world_body, T_world_sensor), m.T_body_sensor(), 1e-12, 1e-12));
}

TEST(SensorMounting, MapsSensorPointsToGeodetic) {
  const LocalFrame world({59.0, 10.5, 0.0});
  const SensorMounting m = starboard_sonar();
  const Pose3 T_world_body{from_roll_pitch_yaw(0, 0, 0), {1000, -500, 60}};
  const Eigen::Vector3d p_sensor(10, 0, 0);
  const GeodeticPoint g = sensor_point_to_geodetic(world, T_world_body, m, p_sensor);
  expect_vector_near(world.to_ned(g), sensor_point_to_world(T_world_body, m, p_sensor), 1e-6);
  // 1 km north and 0.5 km west, 65.5 m below the origin's height, plus 0.1 m because the tangent plane
  // rises above the ellipsoid away from the origin.
  EXPECT_GT(g.lat_deg, 59.0);
  EXPECT_LT(g.lon_deg, 10.5);
  EXPECT_NEAR(g.height_m, -65.5, 0.2);
}

TEST(SensorMounting, OpticalFrameLooksAlongItsZAxis) {
  const Eigen::Quaterniond q = q_fsd_optical();
  expect_vector_near(q * Eigen::Vector3d::UnitZ(), {1, 0, 0});  // optical axis forward
  expect_vector_near(q * Eigen::Vector3d::UnitX(), {0, 1, 0});  // image right = starboard
  expect_vector_near(q * Eigen::Vector3d::UnitY(), {0, 0, 1});  // image down = down
  // A downward-looking camera: optical axis down, image right to starboard, image top forward.
  const Eigen::Quaterniond q_body_camera = from_roll_pitch_yaw(0, -kPi / 2, 0) * q;
  expect_vector_near(q_body_camera * Eigen::Vector3d::UnitZ(), {0, 0, 1});
  expect_vector_near(q_body_camera * Eigen::Vector3d::UnitX(), {0, 1, 0});
  expect_vector_near(q_body_camera * -Eigen::Vector3d::UnitY(), {1, 0, 0});
}

TEST(SensorMounting, CheckNamesWhatIsWrong) {
  EXPECT_FALSE(starboard_sonar().check());
  SensorMounting m = starboard_sonar();
  m.q_body_sensor.coeffs() *= 0.5;
  EXPECT_EQ(*m.check(), "sss_stbd: q_body_sensor has norm 0.5, must be 1 (+-1e-6)");
  m = starboard_sonar();
  m.lever_arm_body_m.y() = NAN;
  EXPECT_EQ(*m.check(), "sss_stbd: lever_arm_body_m is not finite");
  m = starboard_sonar();
  m.q_body_sensor.w() = NAN;
  EXPECT_TRUE(m.check());
  m = starboard_sonar();
  m.sensor.clear();
  EXPECT_TRUE(m.check());
}

}  // namespace
}  // namespace auvkit::geo
