// The range-only sonars, each a ProfilePing on /sonar/profile/<name>:
//   "profiler"     beams in the sonar's x-y plane over a sector (a multibeam or mechanically scanned
//                  profiler with a narrow, e.g. 1-degree, aperture across the plane);
//   "echosounder"  one beam, a cone (e.g. 6 degrees) along x: mount it looking down;
//   "obstacle"     one beam, a cone (e.g. 6 degrees) along x: mount it looking ahead.
// Each beam casts a few rays over its -3 dB width; its range is the nearest hit whose strength
// s B = rho cos^n(iota) B (echo_model.h) reaches detection_threshold, its intensity that strength.
// Range errors, outliers and dropouts: RangeErrors (echo_model.h).
#include <cmath>
#include <limits>
#include <numbers>

#include "auvkit/sonar.pb.h"
#include "sim/sonar/echo_model.h"

namespace auvkit::sim::sonar {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct BeamRay {
  Eigen::Vector3f dir_sensor;
  float pattern;
  float solid_angle;
};

struct RangeSonarParams {
  std::vector<double> beam_angles_rad;        // about the sonar z axis, from x toward y
  std::vector<BeamRay> rays;                  // one beam's rays, about the x axis
  double beam_width_in_plane_rad = 1 * kDeg;  // ProfilePing fields
  double beam_width_across_rad = 1 * kDeg;
  double min_range_m = 0.3;
  double max_range_m = 50.0;
  double detection_threshold = 1e-3;
  double frequency_hz = 1e6;
  double incidence_exponent = 2.0;
  double surface_backscatter = 0.01;
  RangeErrors errors;
};

class RangeSonar final : public Sensor {
 public:
  RangeSonar(const std::string& name, const geo::SensorMounting& mounting, double rate_hz, Rng rng,
             RangeSonarParams p)
      : Sensor(name, mounting, rate_hz, rng),
        p_(std::move(p)),
        topic_("/sonar/profile/" + name),
        truth_topic_(sightings_topic(topic_)) {
    for (double theta : p_.beam_angles_rad) {
      const Eigen::AngleAxisf about_z(static_cast<float>(theta), Eigen::Vector3f::UnitZ());
      for (const BeamRay& r : p_.rays) dir_.push_back(about_z * r.dir_sensor);
    }
    rays_.resize(dir_.size());
    hits_.resize(dir_.size());
    echo_.incidence_exponent = p_.incidence_exponent;
    echo_.surface_backscatter = p_.surface_backscatter;
    ping_.set_frame_id(name);
    ping_.set_sensor(name);
    ping_.set_frequency_hz(p_.frequency_hz);
    ping_.set_beam_width_in_plane_rad(p_.beam_width_in_plane_rad);
    ping_.set_beam_width_across_plane_rad(p_.beam_width_across_rad);
    for (double theta : p_.beam_angles_rad) ping_.add_angles_rad(static_cast<float>(theta));
  }

  std::vector<std::string> topics() const override { return {topic_, truth_topic_}; }

  void sample(const SensorContext& ctx) override {
    // Draw the ping dropout first so that a dropped ping still advances the noise the same way.
    const bool dropped = rng().bernoulli(p_.errors.ping_dropout_probability);
    const geo::Pose3 T_world_sensor = sensor_pose(ctx.truth);
    const Eigen::Matrix3f R = T_world_sensor.q.toRotationMatrix().cast<float>();
    const Eigen::Vector3f origin = T_world_sensor.p_m.cast<float>();
    for (std::size_t k = 0; k < rays_.size(); ++k) {
      rays_[k].origin_m = origin;
      rays_[k].direction = R * dir_[k];
      rays_[k].max_range_m = static_cast<float>(p_.max_range_m);
    }
    ctx.caster.cast(rays_, hits_);
    ping_.clear_ranges_m();
    ping_.clear_intensities();
    sightings_.clear();
    const std::size_t per_beam = p_.rays.size();
    const float nan = std::numeric_limits<float>::quiet_NaN();
    for (std::size_t b = 0; b < p_.beam_angles_rad.size(); ++b) {
      double best_m = std::numeric_limits<double>::infinity();
      double best_strength = 0.0;
      for (std::size_t i = 0; i < per_beam; ++i) {
        const std::size_t k = b * per_beam + i;
        const RayHit& hit = hits_[k];
        if (!hit.hit() || hit.range_m < p_.min_range_m) continue;
        const float c = cos_incidence(hit, rays_[k].direction);
        const double strength = echo_.strength(hit, c) * p_.rays[i].pattern;
        if (hit.kind == HitKind::kObject) {
          const double area =
              double(hit.range_m) * hit.range_m * p_.rays[i].solid_angle / std::max(double(c), 0.05);
          sightings_.add(hit.target, 0, static_cast<double>(ping_number_), static_cast<double>(b), area,
                         shadow_in_range(rays_[k], hit, ctx.world.seabed, p_.max_range_m));
        }
        if (strength >= p_.detection_threshold && hit.range_m < best_m) {
          best_m = hit.range_m;
          best_strength = strength;
        }
      }
      // Errors are drawn for every beam, detected or not, to keep the noise streams aligned.
      const double noise = rng().normal();
      const bool outlier = rng().bernoulli(p_.errors.outlier_probability);
      const double outlier_m = rng().uniform(p_.min_range_m, p_.max_range_m);
      const bool beam_dropout = rng().bernoulli(p_.errors.beam_dropout_probability);
      float range = nan;
      if (std::isfinite(best_m) && !beam_dropout) {
        const double sigma = p_.errors.sigma0_m + p_.errors.sigma_fraction * best_m;
        range = static_cast<float>(outlier ? outlier_m : std::max(best_m + sigma * noise, 0.0));
      }
      ping_.add_ranges_m(range);
      ping_.add_intensities(std::isnan(range) ? 0.0f : static_cast<float>(best_strength));
    }
    ++ping_number_;
    if (dropped) return;
    ping_.set_stamp_ns(ctx.truth.stamp_ns);
    ping_.set_ping_number(ping_number_ - 1);
    ping_.set_sound_speed_mps(ctx.world.sound_speed_mps);
    ctx.out.write(topic_, ctx.truth.stamp_ns, ping_);
    sightings_.write(ctx, truth_topic_, name(), topic_, T_world_sensor);
  }

 private:
  RangeSonarParams p_;
  std::string topic_, truth_topic_;
  EchoModel echo_;
  std::vector<Eigen::Vector3f> dir_;
  std::vector<Ray> rays_;
  std::vector<RayHit> hits_;
  SightingCollector sightings_;
  ProfilePing ping_;
  uint64_t ping_number_ = 0;
};

// Direction at in-plane angle a (about z) and across-plane angle e (+ = down), about x.
Eigen::Vector3f direction(double a, double e) {
  return Eigen::Vector3d(std::cos(e) * std::cos(a), std::cos(e) * std::sin(a), std::sin(e)).cast<float>();
}

// A cone of full -3 dB width w about x: its axis and `rings` rings of 6, 12, ... rays out to w / 2.
std::vector<BeamRay> cone_rays(double width_rad, int rings) {
  std::vector<BeamRay> rays;
  const double cell = width_rad / (2.0 * rings + 1.0);  // angular size each ray stands for
  rays.push_back({Eigen::Vector3f::UnitX(), 1.0f, static_cast<float>(cell * cell)});
  for (int ring = 1; ring <= rings; ++ring) {
    const double gamma = 0.5 * width_rad * ring / rings;
    const int count = 6 * ring;
    for (int j = 0; j < count; ++j) {
      const double beta = 2.0 * std::numbers::pi * j / count;
      const Eigen::Vector3d d(std::cos(gamma), std::sin(gamma) * std::cos(beta),
                              std::sin(gamma) * std::sin(beta));
      rays.push_back({d.cast<float>(), static_cast<float>(gaussian_pattern(gamma, width_rad, 0.0)),
                      static_cast<float>(cell * cell)});
    }
  }
  return rays;
}

void read_common(Config& c, RangeSonarParams& p, double frequency_hz, double min_range_m, double max_range_m,
                 const RangeErrors& errors) {
  p.frequency_hz = c.number("frequency_hz", frequency_hz, {.min = 1e3, .max = 5e6});
  p.min_range_m = c.number("min_range_m", min_range_m, {.min = 0.0});
  p.max_range_m = c.number("max_range_m", max_range_m, {.min = 0.0, .min_exclusive = true});
  if (p.max_range_m <= p.min_range_m) c.fail("max_range_m", "must be > min_range_m");
  p.detection_threshold = c.number("detection_threshold", 1e-3, {.min = 0.0});
  p.incidence_exponent = c.number("incidence_exponent", 2.0, {.min = 0.0, .max = 10.0});
  p.surface_backscatter = c.number("surface_backscatter", 0.01, {.min = 0.0, .max = 1.0});
  p.errors = read_range_errors(c, errors);
}

std::unique_ptr<Sensor> make_profiler(Config& c, const std::string& name, const geo::SensorMounting& mounting,
                                      double rate_hz, const SensorBuildContext& build) {
  RangeSonarParams p;
  const double sector = c.number("sector_deg", 120.0, {.min = 0.0, .max = 360.0}) * kDeg;
  const auto beams = c.integer("beams", 120, {.min = 1, .max = 4096});
  p.beam_width_in_plane_rad =
      c.number("beam_width_deg", 1.0, {.min = 0.0, .max = 90.0, .min_exclusive = true}) * kDeg;
  p.beam_width_across_rad =
      c.number("aperture_across_deg", 1.0, {.min = 0.0, .max = 90.0, .min_exclusive = true}) * kDeg;
  const auto rays_across = c.integer("rays_across", 3, {.min = 1, .max = 64});
  read_common(c, p, 1e6, 0.3, 50.0, RangeErrors{.sigma0_m = 0.01, .sigma_fraction = 0.002});
  c.finish();
  // A full circle has no end beam at +180 that repeats -180.
  const bool circle = sector >= 2.0 * std::numbers::pi - 1e-9;
  for (int64_t b = 0; b < beams; ++b) {
    const double t =
        beams == 1 ? 0.5 : static_cast<double>(b) / static_cast<double>(circle ? beams : beams - 1);
    p.beam_angles_rad.push_back(beams == 1 ? 0.0 : -0.5 * sector + t * sector);
  }
  const double cell = p.beam_width_across_rad / static_cast<double>(rays_across);
  for (int64_t i = 0; i < rays_across; ++i) {
    const double e =
        ((static_cast<double>(i) + 0.5) / static_cast<double>(rays_across) - 0.5) * p.beam_width_across_rad;
    p.rays.push_back({direction(0.0, e),
                      static_cast<float>(gaussian_pattern(e, p.beam_width_across_rad, 0.0)),
                      static_cast<float>(cell * p.beam_width_in_plane_rad)});
  }
  return std::make_unique<RangeSonar>(name, mounting, rate_hz,
                                      Rng::stream(build.seed, "sonar/profile/" + name), std::move(p));
}

// The single-beam cone sonars differ only in their defaults.
SensorFactory cone_factory(double frequency_hz, double max_range_m, RangeErrors errors) {
  return [=](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
             const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
    RangeSonarParams p;
    const double width =
        c.number("beam_width_deg", 6.0, {.min = 0.0, .max = 90.0, .min_exclusive = true}) * kDeg;
    const auto rings = c.integer("rings", 2, {.min = 0, .max = 16});
    read_common(c, p, frequency_hz, 0.3, max_range_m, errors);
    c.finish();
    p.beam_width_in_plane_rad = p.beam_width_across_rad = width;
    p.beam_angles_rad = {0.0};
    p.rays = cone_rays(width, static_cast<int>(rings));
    return std::make_unique<RangeSonar>(name, mounting, rate_hz,
                                        Rng::stream(build.seed, "sonar/profile/" + name), std::move(p));
  };
}

}  // namespace

SensorType profiler_sensor_type() {
  return {
      "profiler", 5.0,
      "profiling sonar: ProfilePing, beams over a sector in the sonar x-y plane, on /sonar/profile/<name>",
      make_profiler};
}
SensorType echosounder_sensor_type() {
  return {"echosounder", 5.0,
          "single-beam depth sonar (a cone along x, mounted down): ProfilePing on /sonar/profile/<name>",
          cone_factory(200e3, 100.0, RangeErrors{.sigma0_m = 0.02, .sigma_fraction = 0.002})};
}
SensorType obstacle_sensor_type() {
  return {"obstacle", 5.0,
          "forward obstacle-avoidance sonar (a cone along x): ProfilePing on /sonar/profile/<name>",
          cone_factory(500e3, 50.0, RangeErrors{.sigma0_m = 0.05, .sigma_fraction = 0.005})};
}

}  // namespace auvkit::sim::sonar
