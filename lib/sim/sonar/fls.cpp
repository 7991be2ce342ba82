// Forward-looking imaging sonar ("fls"): an ImagingPing of beams x range bins on /sonar/fls/<name>.
//
// Each beam casts rays_vertical x rays_horizontal rays: vertically at the centres of equal cells across
// the vertical aperture (and nothing outside it), horizontally across the beam's -3 dB width. Every hit
// deposits its echo energy (echo_model.h) into its beam's range bins; shadows are the bins that no ray
// reaches because something nearer was hit. Sonar frame: x boresight, y starboard, z down; the tilt is
// the mounting's.
#include <cmath>
#include <numbers>

#include "auvkit/sonar.pb.h"
#include "sim/sonar/echo_model.h"

namespace auvkit::sim::sonar {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;
// A footprint's half-width is at most this many range bins (grazing hits would otherwise smear far).
constexpr double kMaxFootprintBins = 32.0;

struct FlsParams {
  int beams = 60;
  double field_of_view_rad = 90 * kDeg;
  double beam_width_rad = 1.5 * kDeg;
  double vertical_aperture_rad = 15 * kDeg;
  int rays_vertical = 16;
  int rays_horizontal = 2;
  double min_range_m = 0.5;
  double max_range_m = 200.0;
  double range_resolution_m = 0.2;
  double pulse_length_s = 50e-6;
  Quantizer quantizer{.bits = 8, .full_scale = 1.0};
  EchoModel echo;
};

// Presets: the defaults of each key, every one overridable.
struct FlsPreset {
  const char* name;
  int beams;
  double fov_deg, beam_width_deg, vertical_deg, max_range_m, resolution_m, frequency_hz, pulse_s;
};
constexpr FlsPreset kPresets[] = {
    {"seabat6012", 60, 90.0, 1.5, 15.0, 200.0, 0.2, 455e3, 50e-6},
    {"oculus_m750d", 256, 130.0, 1.0, 20.0, 120.0, 0.12, 750e3, 30e-6},
};

class FlsSonar final : public Sensor {
 public:
  FlsSonar(const std::string& name, const geo::SensorMounting& mounting, double rate_hz, Rng rng, FlsParams p)
      : Sensor(name, mounting, rate_hz, rng),
        p_(std::move(p)),
        topic_("/sonar/fls/" + name),
        truth_topic_(sightings_topic(topic_)) {
    rows_ =
        static_cast<std::size_t>(std::floor((p_.max_range_m - p_.min_range_m) / p_.range_resolution_m)) + 1;
    const auto beams = static_cast<std::size_t>(p_.beams);
    const double beam_spacing = p_.field_of_view_rad / p_.beams;
    d_theta_ = p_.beam_width_rad / p_.rays_horizontal;
    d_phi_ = p_.vertical_aperture_rad / p_.rays_vertical;
    ping_.set_frame_id(name);
    ping_.set_sensor(name);
    ping_.set_frequency_hz(p_.echo.frequency_hz);
    ping_.set_beam_count(static_cast<uint32_t>(beams));
    ping_.set_range_count(static_cast<uint32_t>(rows_));
    ping_.set_start_range_m(p_.min_range_m);
    ping_.set_range_resolution_m(p_.range_resolution_m);
    ping_.set_beam_width_horizontal_rad(p_.beam_width_rad);
    ping_.set_beam_width_vertical_rad(p_.vertical_aperture_rad);
    ping_.set_gain_db(p_.echo.gain_db);
    ping_.set_pulse_length_s(p_.pulse_length_s);
    for (std::size_t b = 0; b < beams; ++b) {
      const double theta_b = -0.5 * p_.field_of_view_rad + (static_cast<double>(b) + 0.5) * beam_spacing;
      ping_.add_beam_angles_rad(theta_b);
      for (int iv = 0; iv < p_.rays_vertical; ++iv) {
        const double phi = -0.5 * p_.vertical_aperture_rad + (iv + 0.5) * d_phi_;  // + = down
        for (int ih = 0; ih < p_.rays_horizontal; ++ih) {
          const double dtheta = ((ih + 0.5) / p_.rays_horizontal - 0.5) * p_.beam_width_rad;
          const double theta = theta_b + dtheta;
          const double cp = std::cos(phi), sp = std::sin(phi), ct = std::cos(theta), st = std::sin(theta);
          dir_.emplace_back(cp * ct, cp * st, sp);
          e_phi_.emplace_back(-sp * ct, -sp * st, cp);
          e_theta_.emplace_back(-st, ct, 0.0);
          beam_.push_back(static_cast<uint32_t>(b));
          weight_.push_back(static_cast<float>(gaussian_pattern(dtheta, p_.beam_width_rad, 0.0) *
                                               gaussian_pattern(phi, p_.vertical_aperture_rad, 0.0)));
          solid_angle_.push_back(static_cast<float>(d_theta_ * d_phi_ * cp));
        }
      }
    }
    rays_.resize(dir_.size());
    hits_.resize(dir_.size());
    energy_.resize(rows_ * beams);
    image_.resize(rows_ * beams);
    loss_.resize(rows_);
    tvg_.resize(rows_);
    const double gain = std::pow(10.0, p_.echo.gain_db / 10.0);
    for (std::size_t j = 0; j < rows_; ++j) {
      const double r = p_.min_range_m + static_cast<double>(j) * p_.range_resolution_m;
      loss_[j] = p_.echo.loss(r);
      tvg_[j] = p_.echo.tvg_gain(r) * gain;
      // Samples are amplitudes: the row's amplitude gain is the square root of its intensity gain.
      ping_.add_row_gains(std::sqrt(p_.echo.tvg_gain(r)));
    }
  }

  std::vector<std::string> topics() const override { return {topic_, truth_topic_}; }

  void sample(const SensorContext& ctx) override {
    const geo::Pose3 T_world_sensor = sensor_pose(ctx.truth);
    const Eigen::Matrix3f R = T_world_sensor.q.toRotationMatrix().cast<float>();
    const Eigen::Vector3f origin = T_world_sensor.p_m.cast<float>();
    // Rays hitting beyond the last bin still spread part of their footprint into it.
    const auto max_cast = static_cast<float>(p_.max_range_m + kMaxFootprintBins * p_.range_resolution_m);
    for (std::size_t k = 0; k < rays_.size(); ++k) {
      rays_[k].origin_m = origin;
      rays_[k].direction = R * dir_[k];
      rays_[k].max_range_m = max_cast;
    }
    ctx.caster.cast(rays_, hits_);

    std::fill(energy_.begin(), energy_.end(), 0.0f);
    sightings_.clear();
    const std::size_t beams = static_cast<std::size_t>(p_.beams);
    const double max_footprint_m = 2.0 * kMaxFootprintBins * p_.range_resolution_m;
    const auto nh = static_cast<std::size_t>(p_.rays_horizontal);
    for (std::size_t k = 0; k < rays_.size(); ++k) {
      const RayHit& hit = hits_[k];
      if (!hit.hit()) continue;
      const Eigen::Vector3f& d = rays_[k].direction;
      const float c = cos_incidence(hit, d);
      const double r = hit.range_m;
      const double area_m2 = r * r * solid_angle_[k] / std::max(static_cast<double>(c), 0.05);
      const double energy = p_.echo.strength(hit, c) * area_m2 * weight_[k];
      const double width =
          footprint_m(hit, d, R * e_phi_[k], d_phi_, R * e_theta_[k], d_theta_, max_footprint_m);
      // Vertical neighbours in the same beam: k -+ rays_horizontal.
      const int iv = static_cast<int>(k / nh) % p_.rays_vertical;
      const RayHit* below = iv > 0 ? &hits_[k - nh] : nullptr;
      const RayHit* above = iv + 1 < p_.rays_vertical ? &hits_[k + nh] : nullptr;
      const std::size_t b = beam_[k];
      deposit(energy_.data() + b, rows_, beams, p_.min_range_m, p_.range_resolution_m,
              footprint_interval(hit, width, below, above, 0.5 * max_footprint_m), energy);
      // Rays reach a little past the last row (for the footprints); what lies beyond it is not in the image.
      if (hit.kind == HitKind::kObject && r >= p_.min_range_m && r <= p_.max_range_m) {
        sightings_.add(hit.target, 0, (r - p_.min_range_m) / p_.range_resolution_m, static_cast<double>(b),
                       area_m2, shadow_in_range(rays_[k], hit, ctx.world.seabed, p_.max_range_m));
      }
    }

    const double noise = p_.echo.noise_intensity;
    for (std::size_t j = 0; j < rows_; ++j) {
      for (std::size_t b = 0; b < beams; ++b) {
        const std::size_t i = j * beams + b;
        double intensity = energy_[i] * loss_[j] + noise;
        if (p_.echo.speckle) intensity *= rng().exponential();
        image_[i] = static_cast<float>(intensity * tvg_[j]);
      }
    }
    p_.quantizer.write(image_, *ping_.mutable_samples());
    ping_.set_stamp_ns(ctx.truth.stamp_ns);
    ping_.set_ping_number(ping_number_++);
    ping_.set_sound_speed_mps(ctx.world.sound_speed_mps);
    ctx.out.write(topic_, ctx.truth.stamp_ns, ping_);
    sightings_.write(ctx, truth_topic_, name(), topic_, T_world_sensor);
  }

 private:
  FlsParams p_;
  std::string topic_, truth_topic_;
  std::size_t rows_ = 0;
  double d_theta_ = 0, d_phi_ = 0;
  // Per ray, fixed in the sonar frame: direction, unit vectors across it, beam, beam pattern, solid angle.
  std::vector<Eigen::Vector3f> dir_, e_phi_, e_theta_;
  std::vector<uint32_t> beam_;
  std::vector<float> weight_, solid_angle_;
  // Reused every ping.
  std::vector<Ray> rays_;
  std::vector<RayHit> hits_;
  std::vector<float> energy_, image_;
  std::vector<double> loss_, tvg_;
  SightingCollector sightings_;
  ImagingPing ping_;
  uint64_t ping_number_ = 0;
};

std::unique_ptr<Sensor> make_fls(Config& c, const std::string& name, const geo::SensorMounting& mounting,
                                 double rate_hz, const SensorBuildContext& build) {
  std::vector<std::string> names;
  for (const auto& p : kPresets) names.emplace_back(p.name);
  const std::string preset_name = c.choice("preset", "seabat6012", names);
  const FlsPreset* preset = &kPresets[0];
  for (const auto& p : kPresets) {
    if (preset_name == p.name) preset = &p;
  }
  FlsParams p;
  p.beams = static_cast<int>(c.integer("beams", preset->beams, {.min = 1, .max = 4096}));
  p.field_of_view_rad =
      c.number("field_of_view_deg", preset->fov_deg, {.min = 0.0, .max = 360.0, .min_exclusive = true}) *
      kDeg;
  // Unless given, each beam is as wide as the preset's beam, scaled with the beam spacing.
  const double preset_width_deg =
      preset->beam_width_deg * (p.field_of_view_rad / kDeg / p.beams) / (preset->fov_deg / preset->beams);
  p.beam_width_rad =
      c.number("beam_width_deg", preset_width_deg, {.min = 0.0, .max = 90.0, .min_exclusive = true}) * kDeg;
  p.vertical_aperture_rad = c.number("vertical_aperture_deg", preset->vertical_deg,
                                     {.min = 0.0, .max = 180.0, .min_exclusive = true}) *
                            kDeg;
  p.rays_vertical = static_cast<int>(c.integer("rays_vertical", 16, {.min = 1, .max = 1024}));
  p.rays_horizontal = static_cast<int>(c.integer("rays_horizontal", 2, {.min = 1, .max = 64}));
  p.min_range_m = c.number("min_range_m", 0.5, {.min = 0.0});
  p.max_range_m = c.number("max_range_m", preset->max_range_m, {.min = 0.0, .min_exclusive = true});
  if (p.max_range_m <= p.min_range_m) c.fail("max_range_m", "must be > min_range_m");
  p.range_resolution_m =
      c.number("range_resolution_m", preset->resolution_m, {.min = 0.0, .min_exclusive = true});
  if ((p.max_range_m - p.min_range_m) / p.range_resolution_m > 100000) {
    c.fail("range_resolution_m", "gives more than 100000 range bins");
  }
  p.pulse_length_s = c.number("pulse_length_s", preset->pulse_s, {.min = 0.0});
  p.quantizer.bits = static_cast<int>(c.integer("sample_bits", 8, {.min = 8, .max = 16}));
  if (p.quantizer.bits != 8 && p.quantizer.bits != 16) c.fail("sample_bits", "must be 8 or 16");
  p.quantizer.full_scale = c.number("full_scale", 1.0, {.min = 0.0, .min_exclusive = true});
  p.echo = read_echo_model(c, preset->frequency_hz, 15.0, -155.0);
  c.finish();
  return std::make_unique<FlsSonar>(name, mounting, rate_hz, Rng::stream(build.seed, "sonar/fls/" + name),
                                    std::move(p));
}

}  // namespace

SensorType fls_sensor_type() {
  return {"fls", 10.0, "forward-looking imaging sonar: ImagingPing (beams x range) on /sonar/fls/<name>",
          make_fls};
}

}  // namespace auvkit::sim::sonar
