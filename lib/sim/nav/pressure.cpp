// Pressure depth sensor and single-beam altimeter.
//
// Depth: z = the world z of the sensor origin, p_world = T_world_body p_lever (the body's pitch and roll
// move it), y = q round(e(z) / q) with e the error model (error_model.h) and q the quantization step;
// pressure_pa = p_atm + rho g y (Hydrostatics).
// Altimeter: rays along the sensor's +z (one, or a cone of 1 + 8 rays); the first echo at range r along
// unit world direction d gives altitude = e(r) d_z, with white noise sqrt(s0^2 + (k r)^2).
#include <cmath>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "geo/rotation.h"
#include "sim/nav/error_model.h"
#include "sim/nav/nav_common.h"
#include "sim/nav/nav_models.h"

namespace auvkit::sim::nav {
namespace {

struct DepthOptions {
  std::string topic = "/nav/depth";
  ErrorModelOptions error{.noise_stddev = 0.02};
  double quantization_m = 0.0;
  Hydrostatics water;
  double dropout_probability = 0.0;
};

class DepthSensor final : public Sensor {
 public:
  DepthSensor(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, const DepthOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng), o_(o), error_(o.error) {}

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    if (dropped(rng(), o_.dropout_probability)) return;
    const double z_m = sensor_pose(truth).p_m.z();
    double depth = error_.apply(z_m, truth.t_s, rng());
    if (o_.quantization_m > 0.0) depth = o_.quantization_m * std::round(depth / o_.quantization_m);
    Depth m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(name());
    m.set_sensor(name());
    m.set_depth_m(depth);
    // Quantization adds a uniform error of variance q^2 / 12.
    m.set_depth_stddev_m(
        std::sqrt(std::pow(error_.stddev(), 2) + o_.quantization_m * o_.quantization_m / 12.0));
    m.set_pressure_pa(o_.water.pressure_pa(depth));
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  DepthOptions o_;
  ScalarError error_;
};

struct AltimeterOptions {
  std::string topic = "/nav/altitude";
  double min_range_m = 0.1;
  double max_range_m = 100.0;
  double beam_width_rad = 0.0;
  ErrorModelOptions error{.noise_stddev = 0.01};
  double noise_fraction = 0.0;
  double dropout_probability = 0.0;
};

class Altimeter final : public Sensor {
 public:
  Altimeter(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng,
            const AltimeterOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng), o_(o), error_(o.error) {
    directions_.emplace_back(0.0, 0.0, 1.0);
    if (o_.beam_width_rad > 0.0) {
      // The cone's edge: 8 rays at half the beam width around the axis.
      const double half = o_.beam_width_rad / 2.0;
      for (int i = 0; i < 8; ++i) {
        const double phi = i * std::numbers::pi / 4.0;
        directions_.emplace_back(std::sin(half) * std::cos(phi), std::sin(half) * std::sin(phi),
                                 std::cos(half));
      }
    }
  }

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    if (dropped(rng(), o_.dropout_probability)) return;
    const geo::Pose3 T_world_alt = sensor_pose(truth);
    std::vector<Ray> rays(directions_.size());
    std::vector<RayHit> hits(directions_.size());
    for (std::size_t i = 0; i < rays.size(); ++i) {
      rays[i].origin_m = T_world_alt.p_m.cast<float>();
      rays[i].direction = (T_world_alt.q * directions_[i]).normalized().cast<float>();
      rays[i].max_range_m = static_cast<float>(o_.max_range_m);
    }
    ctx.caster.cast(rays, hits);
    // The first echo: the nearest hit of the cone.
    int first = -1;
    for (std::size_t i = 0; i < hits.size(); ++i) {
      const RayHit& h = hits[i];
      if (!h.hit() || h.kind == HitKind::kSurface || h.range_m < o_.min_range_m || h.range_m > o_.max_range_m)
        continue;
      if (first < 0 || h.range_m < hits[first].range_m) first = static_cast<int>(i);
    }
    Altitude m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(name());
    m.set_sensor(name());
    m.set_valid(first >= 0);
    if (first >= 0) {
      const double range = hits[first].range_m;
      const double measured =
          error_.apply(range, truth.t_s, rng()) + o_.noise_fraction * range * rng().normal();
      const double vertical = rays[first].direction.z();
      m.set_altitude_m(measured * vertical);
      m.set_altitude_stddev_m(std::hypot(error_.stddev(), o_.noise_fraction * range) * std::fabs(vertical));
      m.set_quality(hits[first].reflectivity);
    }
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  AltimeterOptions o_;
  ScalarError error_;
  std::vector<Eigen::Vector3d> directions_;
};

}  // namespace

SensorType depth_type() {
  return {
      "depth", 10.0,
      "pressure depth sensor: depth of its origin and absolute pressure, noise, bias, quantization",
      [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
         const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
        DepthOptions o;
        o.topic = read_topic(c, o.topic);
        o.error = read_error_model(c, "", "_m", 1.0, o.error);
        o.quantization_m = c.number("quantization_m", 0.0, kNonNegative);
        o.water.atmospheric_pa = c.number("atmospheric_pressure_pa", o.water.atmospheric_pa, kNonNegative);
        o.water.water_density_kgpm3 = c.number("water_density_kgpm3", o.water.water_density_kgpm3, kPositive);
        o.water.gravity_mps2 = c.number("gravity_mps2", o.water.gravity_mps2, kPositive);
        o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
        c.finish();
        return std::make_unique<DepthSensor>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
      }};
}

SensorType altimeter_type() {
  return {"altimeter", 5.0, "single-beam altimeter: first echo along the sensor's z axis (optionally a cone)",
          [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
             const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
            AltimeterOptions o;
            o.topic = read_topic(c, o.topic);
            o.min_range_m = c.number("min_range_m", o.min_range_m, kNonNegative);
            o.max_range_m = c.number("max_range_m", o.max_range_m, kPositive);
            if (o.max_range_m <= o.min_range_m) c.fail("max_range_m", "must be > min_range_m");
            o.beam_width_rad = geo::deg_to_rad(c.number("beam_width_deg", 0.0, {.min = 0.0, .max = 90.0}));
            o.error = read_error_model(c, "", "_m", 1.0, o.error);
            o.noise_fraction = c.number("noise_fraction", 0.0, kNonNegative);
            o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
            c.finish();
            return std::make_unique<Altimeter>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
          }};
}

}  // namespace auvkit::sim::nav
