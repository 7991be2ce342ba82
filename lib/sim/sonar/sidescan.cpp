// Side-scan sonar ("sidescan"): a SidescanPing with a port and a starboard channel on /sonar/sss/<name>.
//
// Each side casts a fan of rays in the sonar's across-track (y-z) plane, from straight down to above
// the beam. So that every slant-range sample gets a ray, most rays are spaced evenly in slant range for
// a flat seabed at the altitude below the sonar (depression asin(h / r)); the rest cover the angles that
// could only hit something standing above the seabed or the surface. The hits then form the image as
// in the FLS (echo_model.h): the nadir gap, highlights, shadows and the grazing-angle fall-off come from
// the geometry. Sonar frame: x along track (forward), y starboard, z down.
#include <cmath>
#include <numbers>

#include "auvkit/sonar.pb.h"
#include "sim/sonar/echo_model.h"

namespace auvkit::sim::sonar {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kHalfPi = std::numbers::pi / 2.0;
// A footprint's half-width is at most this many samples (grazing hits would otherwise smear far).
constexpr double kMaxFootprintBins = 32.0;

struct SidescanParams {
  double range_m = 75.0;                          // slant range per side
  int samples = 2000;                             // per channel
  double beam_width_horizontal_rad = 0.5 * kDeg;  // along track
  double beam_width_vertical_rad = 50.0 * kDeg;   // across track
  double depression_rad = 20.0 * kDeg;
  double rays_per_sample = 1.0;
  int rays_along = 1;
  double pulse_length_s = 100e-6;
  Quantizer quantizer{.bits = 16, .full_scale = 4.0};
  EchoModel echo;
};

class SidescanSonar final : public Sensor {
 public:
  SidescanSonar(const std::string& name, const geo::SensorMounting& mounting, double rate_hz, Rng rng,
                SidescanParams p)
      : Sensor(name, mounting, rate_hz, rng),
        p_(std::move(p)),
        topic_("/sonar/sss/" + name),
        truth_topic_(sightings_topic(topic_)) {
    n_ = static_cast<std::size_t>(p_.samples);
    res_m_ = p_.range_m / static_cast<double>(n_ - 1);
    fan_ = std::max<std::size_t>(
        8, static_cast<std::size_t>(std::lround(p_.rays_per_sample * static_cast<double>(n_))));
    const auto along = static_cast<std::size_t>(p_.rays_along);
    depression_.resize(fan_);
    d_depression_.resize(fan_);
    rays_.resize(2 * fan_ * along);
    hits_.resize(rays_.size());
    energy_.resize(2 * n_);
    image_.resize(n_);
    loss_.resize(n_);
    tvg_.resize(n_);
    const double gain = std::pow(10.0, p_.echo.gain_db / 10.0);
    for (std::size_t i = 0; i < n_; ++i) {
      const double r = static_cast<double>(i) * res_m_;
      loss_[i] = p_.echo.loss(r);
      tvg_[i] = p_.echo.tvg_gain(r) * gain;
    }
    for (int a = 0; a < p_.rays_along; ++a) {
      along_angle_.push_back(((a + 0.5) / p_.rays_along - 0.5) * p_.beam_width_horizontal_rad);
    }
    ping_.set_frame_id(name);
    ping_.set_sensor(name);
    for (int side = 0; side < 2; ++side) {
      SidescanChannel& ch = *ping_.add_channels();
      ch.set_side(side == 0 ? SidescanChannel::SIDE_PORT : SidescanChannel::SIDE_STARBOARD);
      ch.set_channel_index(static_cast<uint32_t>(side));
      ch.set_frequency_hz(p_.echo.frequency_hz);
      ch.set_start_range_m(0.0);
      ch.set_slant_range_m(p_.range_m);
      ch.set_gain_db(p_.echo.gain_db);
      // The TVG applied at the last sample, in dB.
      ch.set_tvg_db(10.0 * std::log10(p_.echo.tvg_gain(p_.range_m)));
      ch.set_pulse_length_s(p_.pulse_length_s);
      ch.set_beam_width_horizontal_rad(p_.beam_width_horizontal_rad);
      ch.set_beam_width_vertical_rad(p_.beam_width_vertical_rad);
      ch.set_depression_angle_rad(p_.depression_rad);
    }
  }

  std::vector<std::string> topics() const override { return {topic_, truth_topic_}; }

  void sample(const SensorContext& ctx) override {
    const geo::Pose3 T_world_sensor = sensor_pose(ctx.truth);
    const Eigen::Matrix3f R = T_world_sensor.q.toRotationMatrix().cast<float>();
    const Eigen::Vector3f origin = T_world_sensor.p_m.cast<float>();
    const double altitude_hint_m =
        ctx.world.seabed.depth_at(T_world_sensor.p_m.x(), T_world_sensor.p_m.y()) - T_world_sensor.p_m.z();
    lay_out_fan(altitude_hint_m);

    const std::size_t along = along_angle_.size();
    // Rays hitting beyond the last sample still spread part of their footprint into it.
    const auto max_cast = static_cast<float>(p_.range_m + kMaxFootprintBins * res_m_);
    std::size_t k = 0;
    for (int side = 0; side < 2; ++side) {
      const float y_sign = side == 0 ? -1.0f : 1.0f;
      for (std::size_t i = 0; i < fan_; ++i) {
        const double cd = std::cos(depression_[i]), sd = std::sin(depression_[i]);
        for (std::size_t a = 0; a < along; ++a, ++k) {
          const double ca = std::cos(along_angle_[a]), sa = std::sin(along_angle_[a]);
          const Eigen::Vector3f d_sensor(static_cast<float>(sa), y_sign * static_cast<float>(ca * cd),
                                         static_cast<float>(ca * sd));
          rays_[k].origin_m = origin;
          rays_[k].direction = R * d_sensor;
          rays_[k].max_range_m = max_cast;
        }
      }
    }
    ctx.caster.cast(rays_, hits_);

    std::fill(energy_.begin(), energy_.end(), 0.0f);
    sightings_.clear();
    const double max_footprint_m = 2.0 * kMaxFootprintBins * res_m_;
    const double d_along = p_.beam_width_horizontal_rad / static_cast<double>(along);
    const Eigen::Vector3f e_along = R * Eigen::Vector3f::UnitX();
    double nearest_m = std::numeric_limits<double>::infinity();
    k = 0;
    for (uint32_t side = 0; side < 2; ++side) {
      const float y_sign = side == 0 ? -1.0f : 1.0f;
      float* bins = energy_.data() + side * n_;
      for (std::size_t i = 0; i < fan_; ++i) {
        const double pattern_v = gaussian_pattern(depression_[i] - p_.depression_rad,
                                                  p_.beam_width_vertical_rad, p_.echo.sidelobe_floor);
        // d/d(depression) of the ray direction, unit, in the across-track plane.
        const Eigen::Vector3f e_depression =
            R * Eigen::Vector3f(0.0f, -y_sign * static_cast<float>(std::sin(depression_[i])),
                                static_cast<float>(std::cos(depression_[i])));
        for (std::size_t a = 0; a < along; ++a, ++k) {
          const RayHit& hit = hits_[k];
          if (!hit.hit()) continue;
          const Eigen::Vector3f& d = rays_[k].direction;
          const double r = hit.range_m;
          if (hit.kind != HitKind::kSurface) nearest_m = std::min(nearest_m, r);
          const float c = cos_incidence(hit, d);
          const double solid_angle = d_depression_[i] * d_along;
          const double area_m2 = r * r * solid_angle / std::max(static_cast<double>(c), 0.05);
          const double pattern =
              pattern_v * gaussian_pattern(along_angle_[a], p_.beam_width_horizontal_rad, 0.0);
          const double energy = p_.echo.strength(hit, c) * area_m2 * pattern;
          const double width =
              footprint_m(hit, d, e_depression, d_depression_[i], e_along, d_along, max_footprint_m);
          // Neighbours in the fan (same along-track angle): k -+ along.
          const RayHit* previous = i > 0 ? &hits_[k - along] : nullptr;
          const RayHit* next = i + 1 < fan_ ? &hits_[k + along] : nullptr;
          deposit(bins, n_, 1, 0.0, res_m_,
                  footprint_interval(hit, width, previous, next, 0.5 * max_footprint_m), energy);
          // Rays reach a little past the last sample (for the footprints); beyond it is not in the image.
          if (hit.kind == HitKind::kObject && r <= p_.range_m) {
            sightings_.add(hit.target, side, static_cast<double>(ping_number_), r / res_m_, area_m2,
                           shadow_in_range(rays_[k], hit, ctx.world.seabed, p_.range_m));
          }
        }
      }
    }

    const double sample_rate_hz = ctx.world.sound_speed_mps / (2.0 * res_m_);
    for (int side = 0; side < 2; ++side) {
      const float* bins = energy_.data() + static_cast<std::size_t>(side) * n_;
      for (std::size_t i = 0; i < n_; ++i) {
        double intensity = bins[i] * loss_[i] + p_.echo.noise_intensity;
        if (p_.echo.speckle) intensity *= rng().exponential();
        image_[i] = static_cast<float>(intensity * tvg_[i]);
      }
      SidescanChannel& ch = *ping_.mutable_channels(side);
      ch.set_sample_rate_hz(sample_rate_hz);
      p_.quantizer.write(image_, *ch.mutable_samples());
    }
    ping_.set_stamp_ns(ctx.truth.stamp_ns);
    ping_.set_ping_number(ping_number_);
    ping_.set_sound_speed_mps(ctx.world.sound_speed_mps);
    if (std::isfinite(nearest_m)) {
      ping_.set_altitude_m(nearest_m);
    } else {
      ping_.clear_altitude_m();
    }
    ctx.out.write(topic_, ctx.truth.stamp_ns, ping_);
    sightings_.write(ctx, truth_topic_, name(), topic_, T_world_sensor);
    ++ping_number_;
  }

 private:
  // Depression angles of the fan (+ = below the horizontal) and the angle each ray stands for.
  void lay_out_fan(double altitude_m) {
    const double top = std::max(p_.depression_rad - p_.beam_width_vertical_rad, -80.0 * kDeg);
    std::size_t even_in_range = 0;
    if (std::isfinite(altitude_m) && altitude_m > 0.1 && altitude_m < p_.range_m) {
      const double far = std::asin(altitude_m / p_.range_m);  // the flat seabed at the last sample
      even_in_range = far > top ? fan_ - fan_ / 10 : fan_;
      const std::size_t m = even_in_range;
      for (std::size_t i = 0; i < m; ++i) {
        const double r =
            altitude_m + (p_.range_m - altitude_m) * static_cast<double>(i) / static_cast<double>(m - 1);
        depression_[i] = std::asin(std::min(altitude_m / r, 1.0));
      }
      const std::size_t u = fan_ - m;
      for (std::size_t j = 0; j < u; ++j) {
        depression_[m + j] = far - (static_cast<double>(j) + 0.5) * (far - top) / static_cast<double>(u);
      }
    } else {  // no seabed in range: evenly in angle from nadir up
      for (std::size_t i = 0; i < fan_; ++i) {
        depression_[i] = kHalfPi - (kHalfPi - top) * static_cast<double>(i) / static_cast<double>(fan_ - 1);
      }
    }
    for (std::size_t i = 0; i < fan_; ++i) {
      const double prev = i == 0 ? depression_[0] : depression_[i - 1];
      const double next = i + 1 == fan_ ? depression_[i] : depression_[i + 1];
      d_depression_[i] = std::abs(prev - next) / (i == 0 || i + 1 == fan_ ? 1.0 : 2.0);
    }
  }

  SidescanParams p_;
  std::string topic_, truth_topic_;
  std::size_t n_ = 0, fan_ = 0;
  double res_m_ = 0;
  std::vector<double> along_angle_, depression_, d_depression_;
  std::vector<Ray> rays_;
  std::vector<RayHit> hits_;
  std::vector<float> energy_, image_;
  std::vector<double> loss_, tvg_;
  SightingCollector sightings_;
  SidescanPing ping_;
  uint64_t ping_number_ = 0;
};

std::unique_ptr<Sensor> make_sidescan(Config& c, const std::string& name, const geo::SensorMounting& mounting,
                                      double rate_hz, const SensorBuildContext& build) {
  SidescanParams p;
  p.range_m = c.number("range_m", 75.0, {.min = 1.0, .max = 1000.0});
  p.samples = static_cast<int>(c.integer("samples", 2000, {.min = 16, .max = 65536}));
  p.beam_width_horizontal_rad =
      c.number("beam_width_horizontal_deg", 0.5, {.min = 0.0, .max = 45.0, .min_exclusive = true}) * kDeg;
  p.beam_width_vertical_rad =
      c.number("beam_width_vertical_deg", 50.0, {.min = 0.0, .max = 180.0, .min_exclusive = true}) * kDeg;
  p.depression_rad = c.number("depression_deg", 20.0, {.min = -30.0, .max = 90.0}) * kDeg;
  p.rays_per_sample = c.number("rays_per_sample", 1.0, {.min = 0.01, .max = 16.0});
  p.rays_along = static_cast<int>(c.integer("rays_along", 1, {.min = 1, .max = 16}));
  p.pulse_length_s = c.number("pulse_length_s", 100e-6, {.min = 0.0});
  p.quantizer.full_scale = c.number("full_scale", 4.0, {.min = 0.0, .min_exclusive = true});
  p.echo = read_echo_model(c, 400e3, 30.0, -125.0);
  c.finish();
  return std::make_unique<SidescanSonar>(name, mounting, rate_hz,
                                         Rng::stream(build.seed, "sonar/sss/" + name), std::move(p));
}

}  // namespace

SensorType sidescan_sensor_type() {
  return {"sidescan", 10.0,
          "side-scan sonar: SidescanPing (port and starboard channels) on /sonar/sss/<name>", make_sidescan};
}

}  // namespace auvkit::sim::sonar
