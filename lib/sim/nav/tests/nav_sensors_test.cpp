// Navigation sensor models against hand-computable geometry: an analytic RayCaster of planes (flat or
// sloping seabed, a hull or a wall), vehicle states set by hand, and statistics over many samples.
#include "sim/nav/nav_sensors.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>
#include <string>
#include <vector>

#include "auvkit/nav.pb.h"
#include "core/error.h"
#include "geo/geodetic.h"
#include "geo/rotation.h"
#include "sim/nav/nav_models.h"

namespace auvkit::sim::nav {
namespace {

using Eigen::Vector3d;
using geo::deg_to_rad;

// Infinite planes n . p = c; a ray hits the nearest one it crosses.
struct Plane {
  Vector3d n;
  double c;
  HitKind kind;
  uint64_t target = 0;
};

class PlaneCaster final : public RayCaster {
 public:
  std::vector<Plane> planes;
  void set_time(double) override {}
  void cast(std::span<const Ray> rays, std::span<RayHit> hits) const override {
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const Vector3d o = rays[i].origin_m.cast<double>(), d = rays[i].direction.cast<double>();
      RayHit best;
      for (const auto& p : planes) {
        const double denom = p.n.dot(d);
        if (std::fabs(denom) < 1e-12) continue;
        const double t = (p.c - p.n.dot(o)) / denom;
        if (t <= 1e-9 || t > rays[i].max_range_m || t >= best.range_m) continue;
        best.kind = p.kind;
        best.range_m = static_cast<float>(t);
        best.normal = (denom > 0 ? -p.n : p.n).cast<float>();
        best.reflectivity = 0.5f;
        best.target = p.target;
      }
      hits[i] = best;
    }
  }
};

Plane flat_seabed(double depth_m) { return {Vector3d::UnitZ(), depth_m, HitKind::kSeabed}; }

struct Captured {
  std::string topic;
  uint64_t log_time_ns;
  std::unique_ptr<google::protobuf::Message> message;
};

class CaptureSink final : public msg::MessageSink {
 public:
  std::vector<Captured> messages;
  void write(std::string_view topic, uint64_t log_time_ns, const google::protobuf::Message& m) override {
    std::unique_ptr<google::protobuf::Message> copy(m.New());
    copy->CopyFrom(m);
    messages.push_back({std::string(topic), log_time_ns, std::move(copy)});
  }
  template <class M>
  const M& at(std::size_t i) const {
    return dynamic_cast<const M&>(*messages.at(i).message);
  }
  template <class M>
  const M& last() const {
    return at<M>(messages.size() - 1);
  }
};

const SensorType& type_named(const std::string& type) {
  static const std::vector<SensorType> types = nav_sensor_types();
  for (const auto& t : types) {
    if (t.type == type) return t;
  }
  throw std::runtime_error("no sensor type " + type);
}

std::unique_ptr<Sensor> make(const std::string& type, const nlohmann::json& keys,
                             const geo::SensorMounting& mounting = {}, uint64_t seed = 7,
                             double rate_hz = 0.0) {
  static std::vector<std::unique_ptr<nlohmann::json>> keep;  // Config refers to its JSON
  keep.push_back(std::make_unique<nlohmann::json>(keys));
  Config c(*keep.back(), "test.json", "sensors[0]");
  const SensorType& t = type_named(type);
  SensorBuildContext build{.seed = seed, .world = nullptr};
  return t.make(c, type, mounting, rate_hz > 0 ? rate_hz : t.default_rate_hz, build);
}

geo::SensorMounting mounting(const Vector3d& lever_m, double roll_deg = 0, double pitch_deg = 0,
                             double yaw_deg = 0) {
  geo::SensorMounting m;
  m.lever_arm_body_m = lever_m;
  m.q_body_sensor =
      geo::from_roll_pitch_yaw(deg_to_rad(roll_deg), deg_to_rad(pitch_deg), deg_to_rad(yaw_deg));
  return m;
}

VehicleTruth truth_at(const Vector3d& p_m, double roll_deg = 0, double pitch_deg = 0, double yaw_deg = 0) {
  VehicleTruth t;
  t.T_world_body.p_m = p_m;
  t.T_world_body.q =
      geo::from_roll_pitch_yaw(deg_to_rad(roll_deg), deg_to_rad(pitch_deg), deg_to_rad(yaw_deg));
  return t;
}

// Runs one sensor at its own period from t = 0.
struct Bench {
  World world;
  PlaneCaster caster;
  CaptureSink sink;

  // Samples at start_s, start_s + period, ...
  void run(Sensor& s, VehicleTruth truth, int samples, double start_s = 0.0) {
    for (int i = 0; i < samples; ++i) {
      truth.t_s = start_s + i * s.period_s();
      truth.stamp_ns = 1'700'000'000'000'000'000ULL + static_cast<uint64_t>(std::llround(truth.t_s * 1e9));
      caster.set_time(truth.t_s);
      SensorContext ctx{truth, world, caster, sink};
      s.sample(ctx);
    }
  }
};

Vector3d vec(const foxglove::Vector3& v) { return {v.x(), v.y(), v.z()}; }

struct Stats {
  double n = 0, sum = 0, sum2 = 0;
  void add(double x) { n += 1, sum += x, sum2 += x * x; }
  double mean() const { return sum / n; }
  double stddev() const { return std::sqrt(sum2 / n - mean() * mean()); }
};

const nlohmann::json kNoiseFreeDvl = {
    {"velocity_noise_stddev_mps", 0.0}, {"velocity_noise_fraction", 0.0}, {"range_noise_stddev_m", 0.0}};

// ---- registry and configuration -------------------------------------------------------------------

TEST(NavRegistry, ListsEveryNavigationTypeOnceWithARate) {
  const auto types = nav_sensor_types();
  std::vector<std::string> names;
  for (const auto& t : types) {
    EXPECT_GT(t.default_rate_hz, 0.0) << t.type;
    EXPECT_FALSE(t.summary.empty()) << t.type;
    names.push_back(t.type);
  }
  EXPECT_EQ(names,
            (std::vector<std::string>{"dvl", "imu", "ahrs", "depth", "altimeter", "gnss", "usbl", "lbl"}));
}

TEST(NavRegistry, EveryFactoryRejectsAnUnknownKeyNamingItsPath) {
  for (const auto& t : nav_sensor_types()) {
    nlohmann::json keys = {{"noise_stdev_m", 1.0}};
    if (t.type == "lbl") keys["beacons"] = {{{"id", "a"}, {"position_m", {0, 0, 10}}}};
    try {
      make(t.type, keys);
      ADD_FAILURE() << t.type << " accepted an unknown key";
    } catch (const core::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("sensors[0].noise_stdev_m"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("test.json"), std::string::npos) << e.what();
    }
  }
}

TEST(NavRegistry, BadValuesAreInputErrors) {
  EXPECT_THROW(make("dvl", {{"max_range_m", 0.2}, {"min_range_m", 0.3}}), core::InputError);
  EXPECT_THROW(make("depth", {{"dropout_probability", 1.5}}), core::InputError);
  EXPECT_THROW(make("imu", {{"preset", "consumer"}}), core::InputError);
  EXPECT_THROW(make("lbl", nlohmann::json::object()), core::InputError);        // no beacons
  EXPECT_THROW(make("lbl", {{"beacons", {{{"id", "a"}}}}}), core::InputError);  // no position
}

// ---- DVL --------------------------------------------------------------------------------------------

TEST(Dvl, JanusBeamsAre30DegreesFromZAt45DegreeAzimuths) {
  const auto d = janus_beam_directions(4, deg_to_rad(30), deg_to_rad(45));
  ASSERT_EQ(d.size(), 4u);
  const double s = std::sin(deg_to_rad(30)) / std::sqrt(2.0), c = std::cos(deg_to_rad(30));
  EXPECT_TRUE(d[0].isApprox(Vector3d(s, s, c), 1e-12));    // forward-starboard
  EXPECT_TRUE(d[1].isApprox(Vector3d(-s, s, c), 1e-12));   // aft-starboard
  EXPECT_TRUE(d[2].isApprox(Vector3d(-s, -s, c), 1e-12));  // aft-port
  EXPECT_TRUE(d[3].isApprox(Vector3d(s, -s, c), 1e-12));   // forward-port
}

TEST(Dvl, FlatSeabedForwardAtOneMetrePerSecondGivesTheVelocityAndTheAltitude) {
  Bench b;
  b.caster.planes = {flat_seabed(20.0)};
  auto dvl = make("dvl", kNoiseFreeDvl);
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = {1, 0, 0};
  b.run(*dvl, t, 1);
  ASSERT_EQ(b.sink.messages.size(), 1u);
  EXPECT_EQ(b.sink.messages[0].topic, "/nav/dvl");
  const auto& m = b.sink.at<DvlVelocity>(0);
  EXPECT_EQ(m.lock(), DvlVelocity::LOCK_BOTTOM);
  EXPECT_TRUE(m.velocity_valid());
  EXPECT_NEAR(m.velocity_mps().x(), 1.0, 1e-9);
  EXPECT_NEAR(m.velocity_mps().y(), 0.0, 1e-9);
  EXPECT_NEAR(m.velocity_mps().z(), 0.0, 1e-9);
  ASSERT_TRUE(m.has_altitude_m());
  EXPECT_NEAR(m.altitude_m(), 10.0, 1e-4);
  ASSERT_EQ(m.beams_size(), 4);
  const double s = std::sin(deg_to_rad(30)) / std::sqrt(2.0);
  for (const auto& beam : m.beams()) {
    EXPECT_TRUE(beam.valid());
    EXPECT_NEAR(beam.range_m(), 10.0 / std::cos(deg_to_rad(30)), 1e-4);
  }
  // b_i = d_i . v: +sin(30)/sqrt(2) for the forward beams, minus for the aft ones.
  EXPECT_NEAR(m.beams(0).velocity_mps(), s, 1e-9);
  EXPECT_NEAR(m.beams(1).velocity_mps(), -s, 1e-9);
  EXPECT_EQ(m.velocity_covariance_size(), 9);
  EXPECT_EQ(m.ping_number(), 1u);
}

TEST(Dvl, LeverArmAndYawRateAddOmegaCrossR) {
  Bench b;
  b.caster.planes = {flat_seabed(20.0)};
  // 2 m forward, 0.5 m down, axes turned 90 deg to starboard (DVL x = body starboard).
  auto dvl = make("dvl", kNoiseFreeDvl, mounting({2.0, 0.0, 0.5}, 0, 0, 90));
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = {1, 0, 0};
  t.angular_velocity_body_radps = {0, 0, 0.1};
  b.run(*dvl, t, 1);
  const auto& m = b.sink.at<DvlVelocity>(0);
  // v_body + w x r = (1, 0, 0) + (0, 0.2, 0); in DVL axes Rz(-90) (1, 0.2, 0) = (0.2, -1, 0).
  EXPECT_NEAR(m.velocity_mps().x(), 0.2, 1e-9);
  EXPECT_NEAR(m.velocity_mps().y(), -1.0, 1e-9);
  EXPECT_NEAR(m.velocity_mps().z(), 0.0, 1e-9);
  EXPECT_NEAR(m.altitude_m(), 9.5, 1e-4);  // the DVL origin is 0.5 m below the body's
}

TEST(Dvl, SlopingSeabedStillGivesTheVelocityOverGround) {
  Bench b;
  // z = 20 + 0.2 x: the seabed deepens to the north.
  b.caster.planes = {
      {Vector3d(-0.2, 0, 1).normalized(), 20.0 / Vector3d(-0.2, 0, 1).norm(), HitKind::kSeabed}};
  auto dvl = make("dvl", kNoiseFreeDvl);
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = {1.5, 0, 0.1};
  b.run(*dvl, t, 1);
  const auto& m = b.sink.at<DvlVelocity>(0);
  EXPECT_TRUE(vec(m.velocity_mps()).isApprox(Vector3d(1.5, 0, 0.1), 1e-9));
  EXPECT_GT(m.beams(0).range_m(), m.beams(1).range_m());  // the forward beams reach deeper water
}

TEST(Dvl, BottomLockIsLostBeyondMaxRangeAndWaterTrackSubtractsTheCurrent) {
  Bench b;
  b.caster.planes = {flat_seabed(200.0)};
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = {1, 0, 0};
  t.current_world_mps = {0.2, 0.1, 0};
  nlohmann::json keys = kNoiseFreeDvl;
  keys["max_range_m"] = 100.0;
  auto dvl = make("dvl", keys);
  b.run(*dvl, t, 1);
  const auto& none = b.sink.at<DvlVelocity>(0);
  EXPECT_EQ(none.lock(), DvlVelocity::LOCK_NONE);
  EXPECT_FALSE(none.velocity_valid());
  EXPECT_FALSE(none.has_altitude_m());
  for (const auto& beam : none.beams()) EXPECT_FALSE(beam.valid());

  keys["max_range_m"] = 250.0;
  auto far = make("dvl", keys);
  b.run(*far, t, 1);
  EXPECT_EQ(b.sink.last<DvlVelocity>().lock(), DvlVelocity::LOCK_BOTTOM);

  keys["max_range_m"] = 100.0;
  keys["water_track"] = true;
  auto water = make("dvl", keys);
  b.run(*water, t, 1);
  const auto& w = b.sink.last<DvlVelocity>();
  EXPECT_EQ(w.lock(), DvlVelocity::LOCK_WATER);
  EXPECT_TRUE(vec(w.velocity_mps()).isApprox(Vector3d(0.8, -0.1, 0), 1e-9));
}

TEST(Dvl, LockOnADriftingObjectMeasuresTheVelocityRelativeToIt) {
  Bench b;
  WorldObject drifting;
  drifting.id = 5;
  drifting.velocity_mps = {0.3, 0.0, 0.0};
  b.world.objects.push_back(drifting);
  b.caster.planes = {{Vector3d::UnitZ(), 15.0, HitKind::kObject, 5}};
  auto dvl = make("dvl", kNoiseFreeDvl);
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = {1, 0, 0};
  b.run(*dvl, t, 1);
  EXPECT_TRUE(vec(b.sink.at<DvlVelocity>(0).velocity_mps()).isApprox(Vector3d(0.7, 0, 0), 1e-9));
}

TEST(Dvl, UpwardLookingUnderAHullLocksOnTheHull) {
  Bench b;
  b.caster.planes = {flat_seabed(60.0), {Vector3d::UnitZ(), 5.0, HitKind::kStructure}};
  // Rolled 180 deg: the DVL's z (its beams) points up; its x stays forward, its y to port.
  auto dvl = make("dvl", kNoiseFreeDvl, mounting({0, 0, 0}, 180, 0, 0));
  VehicleTruth t = truth_at({0, 0, 8});
  t.velocity_body_mps = {0.5, 0.2, 0};
  b.run(*dvl, t, 1);
  const auto& m = b.sink.at<DvlVelocity>(0);
  EXPECT_EQ(m.lock(), DvlVelocity::LOCK_HULL);
  EXPECT_TRUE(vec(m.velocity_mps()).isApprox(Vector3d(0.5, -0.2, 0), 1e-9));
  EXPECT_NEAR(m.beams(2).range_m(), 3.0 / std::cos(deg_to_rad(30)), 1e-4);
  EXPECT_FALSE(m.has_altitude_m());  // altitude is for bottom lock
}

TEST(Dvl, SidewaysLookingAtAVerticalWallLocksOnTheWall) {
  Bench b;
  // A ship's side 10 m to starboard (east, heading north), and a seabed far below.
  b.caster.planes = {flat_seabed(500.0), {Vector3d::UnitY(), 10.0, HitKind::kStructure}};
  // Rolled -90 deg: the DVL's z points to starboard, its y up.
  auto dvl = make("dvl", kNoiseFreeDvl, mounting({0, 0, 0}, -90, 0, 0));
  VehicleTruth t = truth_at({0, 0, 8});
  t.velocity_body_mps = {1.0, 0.1, 0.05};
  b.run(*dvl, t, 1);
  const auto& m = b.sink.at<DvlVelocity>(0);
  EXPECT_EQ(m.lock(), DvlVelocity::LOCK_HULL);
  // Body (u, v, w) in DVL axes: x = u, y = -w (up), z = v (toward the wall).
  EXPECT_TRUE(vec(m.velocity_mps()).isApprox(Vector3d(1.0, -0.05, 0.1), 1e-9));
  for (const auto& beam : m.beams()) EXPECT_NEAR(beam.range_m(), 10.0 / std::cos(deg_to_rad(30)), 1e-4);
}

TEST(Dvl, ThreeBeamsSolveTheVelocityAndTwoDoNot) {
  const auto d = janus_beam_directions(4, deg_to_rad(30), deg_to_rad(45));
  const Vector3d v(0.7, -0.3, 0.05);
  std::vector<Eigen::Vector3d> three(d.begin(), d.begin() + 3);
  std::vector<double> b3, s3(3, 0.01);
  for (const auto& di : three) b3.push_back(di.dot(v));
  const auto sol = solve_beam_velocities(three, b3, s3);
  ASSERT_TRUE(sol.has_value());
  EXPECT_TRUE(sol->velocity_mps.isApprox(v, 1e-12));
  EXPECT_FALSE(solve_beam_velocities({d[0], d[1]}, {b3[0], b3[1]}, {0.01, 0.01}).has_value());

  // Through the sensor: with beams dropping out at random, every message with >= 3 valid beams has the
  // exact velocity, and the others have lost lock.
  Bench b;
  b.caster.planes = {flat_seabed(30.0)};
  nlohmann::json keys = kNoiseFreeDvl;
  keys["beam_dropout_probability"] = 0.3;
  auto dvl = make("dvl", keys);
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = v;
  b.run(*dvl, t, 200);
  int three_beam = 0, lost = 0;
  for (std::size_t i = 0; i < b.sink.messages.size(); ++i) {
    const auto& m = b.sink.at<DvlVelocity>(i);
    int valid = 0;
    for (const auto& beam : m.beams()) valid += beam.valid();
    if (valid >= 3) {
      EXPECT_EQ(m.lock(), DvlVelocity::LOCK_BOTTOM);
      EXPECT_TRUE(vec(m.velocity_mps()).isApprox(v, 1e-9));
      three_beam += valid == 3;
    } else {
      EXPECT_EQ(m.lock(), DvlVelocity::LOCK_NONE);
      EXPECT_FALSE(m.velocity_valid());
      ++lost;
    }
  }
  EXPECT_GT(three_beam, 20);  // 4 * 0.3 * 0.7^3 = 41 % of pings
  EXPECT_GT(lost, 20);        // 1 - 0.7^4 - 4 * 0.3 * 0.7^3 = 35 %
}

TEST(Dvl, BeamAndVelocityNoiseMatchTheConfiguredSigmaAndTheReportedCovariance) {
  Bench b;
  b.caster.planes = {flat_seabed(30.0)};
  auto dvl = make("dvl", {{"velocity_noise_stddev_mps", 0.001}, {"velocity_noise_fraction", 0.002}});
  VehicleTruth t = truth_at({0, 0, 10});
  t.velocity_body_mps = {1, 0, 0};
  const int n = 20000;
  b.run(*dvl, t, n);
  ASSERT_EQ(b.sink.messages.size(), static_cast<std::size_t>(n));
  Stats beam, vx, vz;
  for (int i = 0; i < n; ++i) {
    const auto& m = b.sink.at<DvlVelocity>(i);
    beam.add(m.beams(0).velocity_mps());
    vx.add(m.velocity_mps().x());
    vz.add(m.velocity_mps().z());
  }
  const double sigma_beam = std::hypot(0.001, 0.002 * 1.0);
  EXPECT_NEAR(beam.stddev(), sigma_beam, 0.03 * sigma_beam);
  // Janus 4 x 30 deg: D^T D = diag(2 sin^2 30, 2 sin^2 30, 4 cos^2 30): sigma_x = sigma / (sqrt(2) sin 30).
  const double sigma_x = sigma_beam / (std::sqrt(2.0) * 0.5),
               sigma_z = sigma_beam / (2.0 * std::cos(deg_to_rad(30)));
  EXPECT_NEAR(vx.stddev(), sigma_x, 0.03 * sigma_x);
  EXPECT_NEAR(vz.stddev(), sigma_z, 0.03 * sigma_z);
  EXPECT_NEAR(vx.mean(), 1.0, 4 * sigma_x / std::sqrt(n));
  const auto& m = b.sink.at<DvlVelocity>(0);
  EXPECT_NEAR(m.velocity_covariance(0), sigma_x * sigma_x, 1e-6 * sigma_x * sigma_x);
  EXPECT_NEAR(m.velocity_covariance(8), sigma_z * sigma_z, 1e-6 * sigma_z * sigma_z);
  EXPECT_NEAR(m.figure_of_merit_mps(), sigma_x, 1e-9);
}

TEST(Dvl, SameSeedSameValuesOtherSeedOtherValues) {
  auto run = [](uint64_t seed) {
    Bench b;
    b.caster.planes = {flat_seabed(30.0)};
    auto dvl = make("dvl", {{"velocity_bias_stddev_mps", 0.001}, {"velocity_bias_tau_s", 10.0}}, {}, seed);
    VehicleTruth t = truth_at({0, 0, 10});
    t.velocity_body_mps = {1, 0, 0};
    b.run(*dvl, t, 50);
    std::string bytes;
    for (const auto& c : b.sink.messages) bytes += c.message->SerializeAsString();
    return bytes;
  };
  EXPECT_EQ(run(3), run(3));
  EXPECT_NE(run(3), run(4));
}

// ---- IMU and AHRS -----------------------------------------------------------------------------------

TEST(Imu, AtRestLevelReadsMinusGravityUpAndZeroRatesPlusBias) {
  Bench b;
  auto imu = make("imu", {{"preset", "ideal"},
                          {"gyro_bias_deg_per_h", {36.0, 0.0, -18.0}},
                          {"accel_bias_mps2", {0.01, 0.02, 0.03}}});
  b.run(*imu, truth_at({5, 5, 20}), 1);
  const auto& m = b.sink.at<auvkit::Imu>(0);
  EXPECT_EQ(b.sink.messages[0].topic, "/nav/imu");
  const double deg_per_h = std::numbers::pi / 180.0 / 3600.0;
  EXPECT_TRUE(vec(m.angular_velocity_radps()).isApprox(Vector3d(36, 0, -18) * deg_per_h, 1e-12));
  EXPECT_TRUE(vec(m.linear_acceleration_mps2()).isApprox(Vector3d(0.01, 0.02, -9.81 + 0.03), 1e-12));
}

TEST(Imu, RolledStarboardDownGravityAppearsOnMinusY) {
  Bench b;
  auto imu = make("imu", {{"preset", "ideal"}});
  b.run(*imu, truth_at({0, 0, 20}, 90, 0, 30), 1);
  EXPECT_TRUE(
      vec(b.sink.at<auvkit::Imu>(0).linear_acceleration_mps2()).isApprox(Vector3d(0, -9.81, 0), 1e-9));
}

TEST(Imu, LeverArmUnderYawRateAddsTheCentripetalTerm) {
  Bench b;
  // 1 m forward of the body origin, axes turned 90 deg to starboard (IMU x = body starboard).
  auto imu = make("imu", {{"preset", "ideal"}}, mounting({1, 0, 0}, 0, 0, 90));
  VehicleTruth t = truth_at({0, 0, 20});
  t.angular_velocity_body_radps = {0, 0, 1};
  b.run(*imu, t, 1);
  const auto& m = b.sink.at<auvkit::Imu>(0);
  // w x (w x r) = (-1, 0, 0) in body; f_body = (-1, 0, -9.81); Rz(-90) maps (x, y) to (y, -x).
  EXPECT_TRUE(vec(m.linear_acceleration_mps2()).isApprox(Vector3d(0, 1, -9.81), 1e-9));
  EXPECT_TRUE(vec(m.angular_velocity_radps()).isApprox(Vector3d(0, 0, 1), 1e-12));
}

TEST(Imu, AngleRandomWalkGivesSigmaArwTimesSqrtRate) {
  Bench b;
  auto imu =
      make("imu", {{"preset", "ideal"}, {"gyro_arw_deg_per_sqrt_h", 0.6}, {"accel_vrw_mps_per_sqrt_h", 0.06}},
           {}, 7, 100.0);
  const int n = 20000;
  b.run(*imu, truth_at({0, 0, 20}), n);
  Stats gx, az;
  for (int i = 0; i < n; ++i) {
    const auto& m = b.sink.at<auvkit::Imu>(i);
    gx.add(m.angular_velocity_radps().x());
    az.add(m.linear_acceleration_mps2().z());
  }
  const double sigma_g = deg_to_rad(0.6) / 60.0 * 10.0;  // 0.6 deg/sqrt(h) at 100 Hz = 1.745e-3 rad/s
  const double sigma_a = 0.06 / 60.0 * 10.0;             // 0.06 m/s/sqrt(h) at 100 Hz = 0.01 m/s^2
  EXPECT_NEAR(gx.stddev(), sigma_g, 0.03 * sigma_g);
  EXPECT_NEAR(az.stddev(), sigma_a, 0.03 * sigma_a);
  EXPECT_NEAR(az.mean(), -9.81, 4 * sigma_a / std::sqrt(n));
  EXPECT_NEAR(b.sink.at<auvkit::Imu>(0).angular_velocity_covariance(0), sigma_g * sigma_g, 1e-15);
}

TEST(Imu, PresetsOrderTheGradesByNoise) {
  auto spread = [](const std::string& preset) {
    Bench b;
    auto imu = make("imu", {{"preset", preset}}, {}, 7, 100.0);
    b.run(*imu, truth_at({0, 0, 20}), 2000);
    Stats s;
    for (std::size_t i = 0; i < b.sink.messages.size(); ++i)
      s.add(b.sink.at<auvkit::Imu>(i).angular_velocity_radps().x());
    return s.stddev();
  };
  EXPECT_GT(spread("mems"), 3 * spread("tactical"));
  EXPECT_GT(spread("tactical"), 3 * spread("navigation"));
}

TEST(Ahrs, HeadingBiasAndMagneticDeclinationShiftTheHeading) {
  Bench b;
  auto ahrs = make("ahrs", {{"roll_pitch_noise_stddev_deg", 0.0},
                            {"heading_noise_stddev_deg", 0.0},
                            {"heading_bias_stddev_deg", 0.0},
                            {"heading_bias_deg", 2.0},
                            {"heading_reference", "magnetic"},
                            {"magnetic_declination_deg", 5.0}});
  b.run(*ahrs, truth_at({0, 0, 10}, 3, -4, 100), 1);
  const auto& m = b.sink.at<Attitude>(0);
  EXPECT_EQ(m.heading_reference(), Attitude::HEADING_MAGNETIC);
  EXPECT_EQ(m.frame_id(), "body");
  EXPECT_NEAR(m.roll_rad(), deg_to_rad(3), 1e-9);
  EXPECT_NEAR(m.pitch_rad(), deg_to_rad(-4), 1e-9);
  EXPECT_NEAR(m.heading_rad(), deg_to_rad(100 - 5 + 2), 1e-9);
}

TEST(Ahrs, HeadingNoiseMatchesSigmaAndWrapsAtPlusMinusPi) {
  Bench b;
  auto ahrs = make("ahrs", {{"heading_noise_stddev_deg", 0.5}, {"heading_bias_stddev_deg", 0.0}});
  b.run(*ahrs, truth_at({0, 0, 10}, 0, 0, 180), 10000);
  Stats h;
  for (std::size_t i = 0; i < b.sink.messages.size(); ++i) {
    const double heading = b.sink.at<Attitude>(i).heading_rad();
    EXPECT_LE(std::fabs(heading), std::numbers::pi);
    h.add(geo::angle_diff(heading, std::numbers::pi));
  }
  EXPECT_NEAR(h.stddev(), deg_to_rad(0.5), 0.03 * deg_to_rad(0.5));
}

// ---- depth and altimeter ----------------------------------------------------------------------------

TEST(Depth, LeverArmUnderPitchGivesTheDepthOfTheSensorAndItsPressure) {
  Bench b;
  auto depth = make("depth", {{"noise_stddev_m", 0.0}}, mounting({1.0, 0.0, 0.5}));
  b.run(*depth, truth_at({0, 0, 10}, 0, 10, 45), 1);
  const auto& m = b.sink.at<Depth>(0);
  // Nose up 10 deg lifts the forward lever arm: z = 10 - 1 sin 10 + 0.5 cos 10.
  const double z = 10.0 - std::sin(deg_to_rad(10)) + 0.5 * std::cos(deg_to_rad(10));
  EXPECT_NEAR(m.depth_m(), z, 1e-12);
  EXPECT_NEAR(m.pressure_pa(), 101325.0 + 1025.0 * 9.80665 * z, 1e-6);
}

TEST(Depth, NoiseBiasAndQuantization) {
  Bench b;
  auto noisy = make("depth", {{"noise_stddev_m", 0.05}, {"bias_m", 0.2}});
  b.run(*noisy, truth_at({0, 0, 30}), 20000);
  Stats s;
  for (std::size_t i = 0; i < b.sink.messages.size(); ++i) s.add(b.sink.at<Depth>(i).depth_m());
  EXPECT_NEAR(s.stddev(), 0.05, 0.03 * 0.05);
  EXPECT_NEAR(s.mean(), 30.2, 0.005);

  Bench q;
  auto quantized = make("depth", {{"noise_stddev_m", 0.05}, {"quantization_m", 0.1}});
  q.run(*quantized, truth_at({0, 0, 30}), 100);
  for (std::size_t i = 0; i < q.sink.messages.size(); ++i) {
    const double d = q.sink.at<Depth>(i).depth_m();
    EXPECT_NEAR(d * 10.0, std::round(d * 10.0), 1e-6);
  }
}

TEST(Depth, OutliersHitTheConfiguredFractionWithTheConfiguredMagnitude) {
  Bench b;
  auto depth =
      make("depth", {{"noise_stddev_m", 0.0}, {"outlier_probability", 0.1}, {"outlier_magnitude_m", 5.0}});
  const int n = 10000;
  b.run(*depth, truth_at({0, 0, 30}), n);
  int high = 0, low = 0;
  for (int i = 0; i < n; ++i) {
    const double e = b.sink.at<Depth>(i).depth_m() - 30.0;
    if (std::fabs(e) < 1e-9) continue;
    EXPECT_NEAR(std::fabs(e), 5.0, 1e-9);
    (e > 0 ? high : low) += 1;
  }
  EXPECT_NEAR(high + low, 0.1 * n, 120.0);  // binomial sigma 30
  EXPECT_NEAR(high, low, 150.0);
}

TEST(Depth, GaussMarkovBiasHasItsSigmaAndCorrelationTime) {
  Bench b;
  // 10 Hz for 2000 s with tau = 1 s: the bias decorrelates ~1000 times; lag-one correlation exp(-0.1).
  auto depth =
      make("depth", {{"noise_stddev_m", 0.0}, {"bias_stddev_m", 0.1}, {"bias_tau_s", 1.0}}, {}, 7, 10.0);
  const int n = 20000;
  b.run(*depth, truth_at({0, 0, 30}), n);
  Stats s;
  double lag1 = 0.0, previous = 0.0;
  for (int i = 0; i < n; ++i) {
    const double e = b.sink.at<Depth>(i).depth_m() - 30.0;
    s.add(e);
    if (i > 0) lag1 += e * previous;
    previous = e;
  }
  EXPECT_NEAR(s.stddev(), 0.1, 0.01);
  EXPECT_NEAR(lag1 / (n - 1) / (0.1 * 0.1), std::exp(-0.1), 0.05);
}

TEST(Depth, DropoutsRemoveTheConfiguredFractionOfSamples) {
  Bench b;
  auto depth = make("depth", {{"dropout_probability", 0.3}});
  const int n = 10000;
  b.run(*depth, truth_at({0, 0, 30}), n);
  // Binomial sigma sqrt(n p (1 - p)) = 46: 200 is more than 4 sigma.
  EXPECT_NEAR(static_cast<double>(b.sink.messages.size()), 0.7 * n, 200.0);
}

TEST(Altimeter, MeasuresTheVerticalAltitudeAndIsInvalidBeyondMaxRange) {
  Bench b;
  b.caster.planes = {flat_seabed(30.0)};
  auto alt = make("altimeter", {{"noise_stddev_m", 0.0}, {"max_range_m", 50.0}});
  b.run(*alt, truth_at({0, 0, 10}), 1);
  EXPECT_TRUE(b.sink.last<Altitude>().valid());
  EXPECT_NEAR(b.sink.last<Altitude>().altitude_m(), 20.0, 1e-4);
  // Pitched 20 deg the slant range is 20 / cos 20, the reported altitude still the vertical 20 m.
  b.run(*alt, truth_at({0, 0, 10}, 0, 20, 0), 1);
  EXPECT_NEAR(b.sink.last<Altitude>().altitude_m(), 20.0, 1e-4);
  b.caster.planes = {flat_seabed(80.0)};
  b.run(*alt, truth_at({0, 0, 10}), 1);  // 70 m above the seabed: beyond 50 m
  EXPECT_FALSE(b.sink.last<Altitude>().valid());
}

// ---- GNSS, USBL, LBL --------------------------------------------------------------------------------

TEST(Gnss, FixesOnlyNearTheSurfaceAndLatLonRoundTripsThroughLocalFrame) {
  Bench b;
  b.world.origin_latitude_deg = 59.9;
  b.world.origin_longitude_deg = 10.7;
  // A mast antenna 0.5 m above the body origin.
  auto gnss = make("gnss",
                   {{"horizontal_noise_stddev_m", 0.0},
                    {"horizontal_bias_stddev_m", 0.0},
                    {"vertical_noise_stddev_m", 0.0}},
                   mounting({0.2, 0, -0.5}));
  b.run(*gnss, truth_at({120, -40, 5.0}), 5);  // antenna at 4.5 m: nothing
  EXPECT_TRUE(b.sink.messages.empty());
  b.run(*gnss, truth_at({120, -40, 0.6}, 0, 0, 90), 1);  // antenna at 0.1 m
  ASSERT_EQ(b.sink.messages.size(), 1u);
  const auto& m = b.sink.at<PositionFix>(0);
  EXPECT_EQ(m.source(), PositionFix::SOURCE_GNSS);
  EXPECT_EQ(m.fix_type(), PositionFix::FIX_SINGLE);
  const geo::LocalFrame frame({59.9, 10.7, 0.0});
  const Vector3d p = frame.to_ned({m.latitude_deg(), m.longitude_deg(), m.height_m()});
  // Heading east: the antenna 0.2 m forward is 0.2 m east of the body origin.
  EXPECT_TRUE(p.isApprox(Vector3d(120, -39.8, 0.1), 1e-9)) << p.transpose();
  EXPECT_EQ(m.covariance_ned_size(), 9);
}

TEST(Gnss, HorizontalNoiseMatchesSigma) {
  Bench b;
  auto gnss = make("gnss", {{"horizontal_noise_stddev_m", 1.5}, {"horizontal_bias_stddev_m", 0.0}});
  b.run(*gnss, truth_at({0, 0, 0}), 10000);
  const geo::LocalFrame frame({0, 0, 0});
  Stats north;
  for (std::size_t i = 0; i < b.sink.messages.size(); ++i) {
    const auto& m = b.sink.at<PositionFix>(i);
    north.add(frame.to_ned({m.latitude_deg(), m.longitude_deg(), m.height_m()}).x());
  }
  EXPECT_NEAR(north.stddev(), 1.5, 0.03 * 1.5);
  EXPECT_NEAR(b.sink.at<PositionFix>(0).covariance_ned(0), 2.25, 1e-12);
}

TEST(Usbl, NoiseFreeFixIsTheTransponderWithItsSlantRange) {
  Bench b;
  auto usbl = make("usbl", {{"range_noise_stddev_m", 0.0},
                            {"angle_noise_stddev_deg", 0.0},
                            {"transceiver_position_m", {0, 0, 2}}});
  b.run(*usbl, truth_at({300, 400, 122}), 1);
  const auto& m = b.sink.at<PositionFix>(0);
  EXPECT_EQ(m.source(), PositionFix::SOURCE_USBL);
  EXPECT_EQ(m.fix_type(), PositionFix::FIX_ACOUSTIC);
  const Vector3d p = geo::LocalFrame({0, 0, 0}).to_ned({m.latitude_deg(), m.longitude_deg(), -m.depth_m()});
  EXPECT_NEAR(p.x(), 300, 1e-3);  // through lat/lon: the tangent plane's curvature is ~ 2 cm at 500 m
  EXPECT_NEAR(p.y(), 400, 1e-3);
  EXPECT_NEAR(m.depth_m(), 122, 1e-9);
  ASSERT_EQ(m.ranges_size(), 1);
  const double slant = std::sqrt(300.0 * 300 + 400.0 * 400 + 120.0 * 120);
  EXPECT_NEAR(m.ranges(0).range_m(), slant, 1e-9);
  EXPECT_NEAR(m.ranges(0).two_way_travel_time_s(), 2 * slant / 1500.0, 1e-12);
}

TEST(Usbl, ErrorGrowsWithSlantRangeAsTheCovarianceSays) {
  auto rms_error = [](double north_m, double* reported) {
    Bench b;
    auto usbl = make("usbl", {{"range_noise_stddev_m", 0.1}, {"angle_noise_stddev_deg", 0.3}});
    const Vector3d truth(north_m, 0, 50);
    b.run(*usbl, truth_at(truth), 3000);
    const geo::LocalFrame frame({0, 0, 0});
    double sum2 = 0;
    for (std::size_t i = 0; i < b.sink.messages.size(); ++i) {
      const auto& m = b.sink.at<PositionFix>(i);
      const Vector3d p = frame.to_ned({m.latitude_deg(), m.longitude_deg(), 0.0});
      sum2 += (p.head<2>() - truth.head<2>()).squaredNorm();
    }
    const auto& m = b.sink.at<PositionFix>(0);
    *reported = std::sqrt(m.covariance_ned(0) + m.covariance_ned(4));
    return std::sqrt(sum2 / b.sink.messages.size());
  };
  double reported_near = 0, reported_far = 0;
  const double near = rms_error(100, &reported_near), far = rms_error(1000, &reported_far);
  EXPECT_GT(far, 6 * near);
  // At 1 km the cross-range error R * 0.3 deg = 5.2 m dominates the 0.1 m of range noise.
  EXPECT_NEAR(far, 1000 * deg_to_rad(0.3), 0.1 * 1000 * deg_to_rad(0.3));
  EXPECT_NEAR(reported_far, far, 0.1 * far);
  EXPECT_NEAR(reported_near, near, 0.1 * near);
}

TEST(Usbl, DelayedPublicationKeepsTheTimeOfValidity) {
  Bench b;
  auto usbl = make("usbl", {{"delay_publication", true}, {"processing_delay_s", 0.5}}, {}, 7, 1.0);
  b.run(*usbl, truth_at({1500, 0, 2}), 1);  // 1 s of travel + 0.5 s: not yet out
  EXPECT_TRUE(b.sink.messages.empty());
  b.run(*usbl, truth_at({1500, 0, 2}), 3, 1.0);  // t = 1, 2, 3: the fix of t = 0 at t = 2, of t = 1 at t = 3
  ASSERT_EQ(b.sink.messages.size(), 2u);
  EXPECT_EQ(b.sink.messages[0].log_time_ns, 1'700'000'000'000'000'000ULL);
  EXPECT_EQ(b.sink.at<PositionFix>(0).stamp_ns(), 1'700'000'000'000'000'000ULL);
  EXPECT_EQ(b.sink.at<PositionFix>(1).stamp_ns(), 1'700'000'001'000'000'000ULL);
}

TEST(Lbl, MultilaterationRecoversThePositionAndNeedsThreeBeacons) {
  Bench b;
  b.caster.planes = {flat_seabed(100.0)};
  nlohmann::json beacons = nlohmann::json::array();
  const std::vector<Vector3d> positions = {
      {-500, -500, 100}, {500, -500, 100}, {500, 500, 100}, {-500, 500, 100}};
  for (std::size_t i = 0; i < positions.size(); ++i) {
    beacons.push_back({{"id", "b" + std::to_string(i + 1)},
                       {"position_m", {positions[i].x(), positions[i].y(), positions[i].z()}}});
  }
  auto lbl = make("lbl", {{"beacons", beacons}, {"range_noise_stddev_m", 0.0}, {"depth_stddev_m", 0.0}});
  const Vector3d truth(120, -80, 40);
  b.run(*lbl, truth_at(truth), 1);
  const auto& m = b.sink.at<PositionFix>(0);
  EXPECT_EQ(m.source(), PositionFix::SOURCE_LBL);
  EXPECT_EQ(m.fix_type(), PositionFix::FIX_ACOUSTIC);
  ASSERT_EQ(m.ranges_size(), 4);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(m.ranges(i).valid());
    EXPECT_NEAR(m.ranges(i).range_m(), (positions[i] - truth).norm(), 1e-9);
  }
  const Vector3d p = geo::LocalFrame({0, 0, 0}).to_ned({m.latitude_deg(), m.longitude_deg(), -m.depth_m()});
  EXPECT_NEAR(p.x(), truth.x(), 1e-3);
  EXPECT_NEAR(p.y(), truth.y(), 1e-3);
  EXPECT_NEAR(m.depth_m(), 40.0, 1e-12);

  // A wall at north = 300 hides the two northern beacons: two ranges, no fix.
  b.caster.planes.push_back({Vector3d::UnitX(), 300.0, HitKind::kStructure});
  b.run(*lbl, truth_at(truth), 1);
  const auto& hidden = b.sink.last<PositionFix>();
  EXPECT_EQ(hidden.fix_type(), PositionFix::FIX_NONE);
  int valid = 0;
  for (const auto& r : hidden.ranges()) valid += r.valid();
  EXPECT_EQ(valid, 2);
  EXPECT_FALSE(hidden.ranges(1).valid());  // b2 at north 500
}

TEST(Lbl, MultilaterationWithThreeBeaconsAndItsCovariance) {
  const std::vector<Vector3d> beacons = {{0, 0, 100}, {1000, 0, 100}, {0, 1000, 100}};
  const Vector3d truth(300, 200, 60);
  std::vector<double> ranges;
  for (const auto& bcn : beacons) ranges.push_back((bcn - truth).norm());
  const auto fix = multilaterate_at_depth(beacons, ranges, 60.0, 0.1, {333, 333});
  ASSERT_TRUE(fix.has_value());
  EXPECT_TRUE(fix->position_m.isApprox(truth, 1e-9));
  EXPECT_GT(fix->horizontal_covariance(0, 0), 0.0);
  EXPECT_FALSE(multilaterate_at_depth({beacons[0], beacons[1]}, {ranges[0], ranges[1]}, 60.0, 0.1, {0, 0})
                   .has_value());
}

}  // namespace
}  // namespace auvkit::sim::nav
