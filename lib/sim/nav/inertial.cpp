// IMU (angular rate and specific force) and AHRS (roll, pitch, heading).
//
// IMU, per axis j, in the IMU frame (R_imu_body = q_body_sensor^-1):
//   w_imu = R_imu_body w_body                                        (Earth rotation neglected)
//   f_imu = R_imu_world (a_world + R_world_body (w x (w x r)) - g_world),  g_world = (0, 0, g)
//   y_j   = (1 + s) x_j + b0_j + b_turn_on,j + b_gm,j(t) + n_j + o_j
//   n_j ~ N(0, (N sqrt(rate_hz))^2), N = ARW or VRW as a density (nav_models.h)
// AHRS: the angles of R_world_frame (frame = body or the sensor) plus the error model per angle.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "geo/rotation.h"
#include "sim/nav/error_model.h"
#include "sim/nav/nav_common.h"
#include "sim/nav/nav_models.h"

namespace auvkit::sim::nav {

Eigen::Vector3d specific_force_world(const VehicleTruth& truth, const Eigen::Vector3d& lever_arm_body_m,
                                     double gravity_mps2) {
  const Eigen::Vector3d& w = truth.angular_velocity_body_radps;
  const Eigen::Vector3d centripetal_body = w.cross(w.cross(lever_arm_body_m));
  return truth.acceleration_world_mps2 + truth.T_world_body.rotate(centripetal_body) -
         Eigen::Vector3d(0.0, 0.0, gravity_mps2);
}

double arw_to_rad_per_sqrt_s(double arw_deg_per_sqrt_h) { return geo::deg_to_rad(arw_deg_per_sqrt_h) / 60.0; }
double vrw_to_mps2_per_sqrt_hz(double vrw_mps_per_sqrt_h) { return vrw_mps_per_sqrt_h / 60.0; }

namespace {

constexpr double kDegPerHour = std::numbers::pi / 180.0 / 3600.0;  // deg/h -> rad/s

// Datasheet-style parameters of one triad (gyro: deg/sqrt(h), deg/h; accelerometer: m/s/sqrt(h), m/s^2).
struct TriadSpec {
  double random_walk = 0.0;       // ARW or VRW
  double bias_instability = 0.0;  // Gauss-Markov sigma
  double bias_tau_s = 100.0;
  double turn_on_bias = 0.0;  // sigma of a constant drawn once per axis
  double scale_factor_ppm = 0.0;
  Eigen::Vector3d bias = Eigen::Vector3d::Zero();  // fixed, per axis
  double outlier = 0.0;                            // outlier magnitude (deg/s for the gyro)
};

struct ImuPreset {
  const char* name;
  TriadSpec gyro;
  TriadSpec accel;
};

// Representative grades (order of magnitude of common datasheets, see docs/sim/nav-sensors.md).
const std::array<ImuPreset, 4> kImuPresets{{
    {"ideal", {.bias_tau_s = 0.0}, {.bias_tau_s = 0.0}},
    {"mems",
     {.random_walk = 0.3,
      .bias_instability = 10.0,
      .bias_tau_s = 100.0,
      .turn_on_bias = 200.0,
      .scale_factor_ppm = 1000.0},
     {.random_walk = 0.06,
      .bias_instability = 1e-3,
      .bias_tau_s = 100.0,
      .turn_on_bias = 0.03,
      .scale_factor_ppm = 1000.0}},
    {"tactical",
     {.random_walk = 0.05,
      .bias_instability = 1.0,
      .bias_tau_s = 300.0,
      .turn_on_bias = 3.0,
      .scale_factor_ppm = 100.0},
     {.random_walk = 0.03,
      .bias_instability = 5e-4,
      .bias_tau_s = 300.0,
      .turn_on_bias = 0.01,
      .scale_factor_ppm = 100.0}},
    {"navigation",
     {.random_walk = 0.002,
      .bias_instability = 0.01,
      .bias_tau_s = 3600.0,
      .turn_on_bias = 0.01,
      .scale_factor_ppm = 10.0},
     {.random_walk = 0.005,
      .bias_instability = 2.5e-4,
      .bias_tau_s = 3600.0,
      .turn_on_bias = 5e-4,
      .scale_factor_ppm = 30.0}},
}};

TriadSpec read_triad(Config& c, const std::string& p, const std::string& rw_key, const std::string& rate_unit,
                     const TriadSpec& d) {
  TriadSpec t = d;
  t.random_walk = c.number(p + rw_key, d.random_walk, kNonNegative);
  t.bias_instability = c.number(p + "bias_instability_" + rate_unit, d.bias_instability, kNonNegative);
  t.bias_tau_s = c.number(p + "bias_tau_s", d.bias_tau_s, kNonNegative);
  t.turn_on_bias = c.number(p + "turn_on_bias_" + rate_unit, d.turn_on_bias, kNonNegative);
  t.scale_factor_ppm = c.number(p + "scale_factor_ppm", d.scale_factor_ppm, {.min = -1e5, .max = 1e5});
  t.bias = c.vector3(p + "bias_" + rate_unit, d.bias);
  return t;
}

// One axis error per component, the units converted to SI by `to_si`, the white noise per sample.
struct Triad {
  std::array<ScalarError, 3> axis;
  std::array<GaussMarkov, 3> turn_on;
  double outlier_si = 0.0;

  Triad(const TriadSpec& t, double random_walk_to_si_per_sqrt_s, double to_si, double rate_hz,
        double outlier_to_si) {
    for (int j = 0; j < 3; ++j) {
      axis[j] =
          ScalarError({.noise_stddev = t.random_walk * random_walk_to_si_per_sqrt_s * std::sqrt(rate_hz),
                       .bias = t.bias[j] * to_si,
                       .bias_stddev = t.bias_instability * to_si,
                       .bias_tau_s = t.bias_tau_s,
                       .scale_factor = t.scale_factor_ppm * 1e-6});
      turn_on[j] = GaussMarkov(t.turn_on_bias * to_si, 0.0);
    }
    outlier_si = t.outlier * outlier_to_si;
  }
  Eigen::Vector3d apply(const Eigen::Vector3d& x, double t_s, bool outlier, Rng& rng) {
    Eigen::Vector3d y;
    for (int j = 0; j < 3; ++j) {
      y[j] = axis[j].apply(x[j], t_s, rng) + turn_on[j].at(t_s, rng);
      if (outlier) y[j] += random_sign(rng) * outlier_si;
    }
    return y;
  }
  double variance() const { return axis[0].stddev() * axis[0].stddev(); }
};

struct ImuOptions {
  std::string topic = "/nav/imu";
  std::string preset = "mems";
  TriadSpec gyro, accel;
  double outlier_probability = 0.0;
  double dropout_probability = 0.0;
  double gravity_mps2 = 9.81;
};

class Imu final : public Sensor {
 public:
  Imu(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, const ImuOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng),
        o_(o),
        gyro_(o.gyro, arw_to_rad_per_sqrt_s(1.0), kDegPerHour, rate_hz, std::numbers::pi / 180.0),
        accel_(o.accel, vrw_to_mps2_per_sqrt_hz(1.0), 1.0, rate_hz, 1.0) {}

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    if (dropped(rng(), o_.dropout_probability)) return;
    const Eigen::Quaterniond q_imu_body = mounting().q_body_sensor.conjugate();
    const Eigen::Quaterniond q_imu_world = q_imu_body * truth.T_world_body.q.conjugate();
    const Eigen::Vector3d w_imu = q_imu_body * truth.angular_velocity_body_radps;
    const Eigen::Vector3d f_imu =
        q_imu_world * specific_force_world(truth, mounting().lever_arm_body_m, o_.gravity_mps2);
    const bool outlier = rng().uniform() < o_.outlier_probability;

    auvkit::Imu m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(name());
    m.set_sensor(name());
    set_vector(m.mutable_angular_velocity_radps(), gyro_.apply(w_imu, truth.t_s, outlier, rng()));
    set_vector(m.mutable_linear_acceleration_mps2(), accel_.apply(f_imu, truth.t_s, outlier, rng()));
    set_covariance(m.mutable_angular_velocity_covariance(), gyro_.variance() * Eigen::Matrix3d::Identity());
    set_covariance(m.mutable_linear_acceleration_covariance(),
                   accel_.variance() * Eigen::Matrix3d::Identity());
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  ImuOptions o_;
  Triad gyro_;
  Triad accel_;
};

struct AhrsOptions {
  std::string topic = "/nav/attitude";
  bool body_frame = true;  // report the body's attitude (else the sensor frame's)
  ErrorModelOptions roll_pitch{.noise_stddev = geo::deg_to_rad(0.05)};
  ErrorModelOptions heading{.noise_stddev = geo::deg_to_rad(0.2), .bias_stddev = geo::deg_to_rad(1.0)};
  bool magnetic = false;
  double declination_rad = 0.0;  // east positive: magnetic heading = true heading - declination
  bool report_rates = false;
  double rate_noise_stddev_radps = geo::deg_to_rad(0.01);
  double dropout_probability = 0.0;
};

class Ahrs final : public Sensor {
 public:
  Ahrs(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, const AhrsOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng),
        o_(o),
        roll_(o.roll_pitch),
        pitch_(o.roll_pitch),
        heading_(o.heading) {}

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    if (dropped(rng(), o_.dropout_probability)) return;
    const Eigen::Quaterniond q_world_frame =
        o_.body_frame ? truth.T_world_body.q : Eigen::Quaterniond(sensor_pose(truth).q);
    const geo::RollPitchYaw rpy = geo::roll_pitch_yaw(q_world_frame);
    const double heading_ref = rpy.yaw_rad - (o_.magnetic ? o_.declination_rad : 0.0);

    Attitude m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(o_.body_frame ? "body" : name());
    m.set_sensor(name());
    m.set_roll_rad(geo::wrap_pi(roll_.apply(rpy.roll_rad, truth.t_s, rng())));
    m.set_pitch_rad(std::clamp(pitch_.apply(rpy.pitch_rad, truth.t_s, rng()), -std::numbers::pi / 2,
                               std::numbers::pi / 2));
    m.set_heading_rad(geo::wrap_pi(heading_.apply(heading_ref, truth.t_s, rng())));
    m.set_heading_reference(o_.magnetic ? Attitude::HEADING_MAGNETIC : Attitude::HEADING_TRUE);
    m.set_roll_stddev_rad(roll_.stddev());
    m.set_pitch_stddev_rad(pitch_.stddev());
    m.set_heading_stddev_rad(heading_.stddev());
    if (o_.report_rates) {
      const Eigen::Vector3d w =
          o_.body_frame
              ? truth.angular_velocity_body_radps
              : Eigen::Vector3d(mounting().q_body_sensor.conjugate() * truth.angular_velocity_body_radps);
      Eigen::Vector3d noisy;
      for (int j = 0; j < 3; ++j) noisy[j] = w[j] + o_.rate_noise_stddev_radps * rng().normal();
      set_vector(m.mutable_angular_velocity_radps(), noisy);
    }
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  AhrsOptions o_;
  ScalarError roll_, pitch_, heading_;
};

}  // namespace

SensorType imu_type() {
  return {
      "imu", 100.0,
      "inertial measurement unit: angular rate and specific force, presets ideal/mems/tactical/navigation",
      [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
         const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
        ImuOptions o;
        o.topic = read_topic(c, o.topic);
        std::vector<std::string> names;
        names.reserve(kImuPresets.size());
        for (const auto& p : kImuPresets) names.emplace_back(p.name);
        o.preset = c.choice("preset", o.preset, names);
        const ImuPreset* preset = &kImuPresets[0];
        for (const auto& p : kImuPresets) {
          if (o.preset == p.name) preset = &p;
        }
        o.gyro = read_triad(c, "gyro_", "arw_deg_per_sqrt_h", "deg_per_h", preset->gyro);
        o.accel = read_triad(c, "accel_", "vrw_mps_per_sqrt_h", "mps2", preset->accel);
        o.outlier_probability = c.number("outlier_probability", 0.0, kProbability);
        o.gyro.outlier = c.number("gyro_outlier_deg_per_s", 0.0, kNonNegative);
        o.accel.outlier = c.number("accel_outlier_mps2", 0.0, kNonNegative);
        o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
        o.gravity_mps2 = c.number("gravity_mps2", o.gravity_mps2, kPositive);
        c.finish();
        return std::make_unique<Imu>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
      }};
}

SensorType ahrs_type() {
  return {"ahrs", 20.0,
          "attitude and heading reference: roll, pitch, heading (true or magnetic) with noise and bias",
          [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
             const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
            AhrsOptions o;
            const double deg = std::numbers::pi / 180.0;
            o.topic = read_topic(c, o.topic);
            o.body_frame = c.choice("output_frame", "body", {"body", "sensor"}) == "body";
            o.roll_pitch = read_error_model(c, "roll_pitch_", "_deg", deg, o.roll_pitch);
            o.heading = read_error_model(c, "heading_", "_deg", deg, o.heading);
            o.magnetic = c.choice("heading_reference", "true", {"true", "magnetic"}) == "magnetic";
            o.declination_rad =
                c.number("magnetic_declination_deg", 0.0, {.min = -180.0, .max = 180.0}) * deg;
            o.report_rates = c.boolean("report_rates", false);
            o.rate_noise_stddev_radps = c.number("rate_noise_stddev_deg_per_s", 0.01, kNonNegative) * deg;
            o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
            c.finish();
            return std::make_unique<Ahrs>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
          }};
}

}  // namespace auvkit::sim::nav
