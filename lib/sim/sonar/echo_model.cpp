#include "sim/sonar/echo_model.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace auvkit::sim::sonar {

double thorp_absorption_db_per_km(double frequency_hz) {
  const double f = frequency_hz / 1000.0;  // kHz
  const double f2 = f * f;
  return 0.11 * f2 / (1.0 + f2) + 44.0 * f2 / (4100.0 + f2) + 2.75e-4 * f2 + 0.003;
}

double EchoModel::loss(double range_m) const {
  const double r = std::max(range_m, 1.0);
  return std::pow(10.0, -(40.0 * std::log10(r) + 2.0 * absorption_db_per_m * r) / 10.0);
}

double EchoModel::tvg_gain(double range_m) const {
  if (!tvg) return 1.0;
  const double r = std::max(range_m, 1.0);
  return std::pow(10.0, (tvg_spreading_db * std::log10(r) + 2.0 * absorption_db_per_m * r) / 10.0);
}

EchoModel read_echo_model(Config& c, double default_frequency_hz, double default_gain_db,
                          double default_noise_db) {
  EchoModel m;
  m.frequency_hz = c.number("frequency_hz", default_frequency_hz, {.min = 1e3, .max = 5e6});
  m.absorption_db_per_m =
      c.number("absorption_db_per_km", thorp_absorption_db_per_km(m.frequency_hz), {.min = 0.0, .max = 1e4}) /
      1000.0;
  m.incidence_exponent = c.number("incidence_exponent", 2.0, {.min = 0.0, .max = 10.0});
  m.surface_backscatter = c.number("surface_backscatter", 0.01, {.min = 0.0, .max = 1.0});
  m.sidelobe_floor = std::pow(10.0, c.number("sidelobe_db", -30.0, {.min = -200.0, .max = 0.0}) / 10.0);
  m.noise_intensity =
      std::pow(10.0, c.number("noise_db", default_noise_db, {.min = -400.0, .max = 100.0}) / 10.0);
  m.gain_db = c.number("gain_db", default_gain_db, {.min = -100.0, .max = 100.0});
  m.tvg = c.boolean("tvg", true);
  m.tvg_spreading_db = c.number("tvg_spreading_db", 40.0, {.min = 0.0, .max = 60.0});
  m.speckle = c.boolean("speckle", true);
  return m;
}

RangeInterval footprint_interval(const RayHit& hit, double first_order_m, const RayHit* previous,
                                 const RayHit* next, double max_half_m) {
  const double r = hit.range_m;
  double below = -1.0, above = -1.0;  // half-extents toward shorter and longer ranges, -1 = not set
  for (const RayHit* n : {previous, next}) {
    if (n == nullptr || n->kind != hit.kind || n->target != hit.target) continue;
    const double step = static_cast<double>(n->range_m) - r;
    if (std::abs(step) > 3.0 * first_order_m + 1e-6) continue;
    (step < 0.0 ? below : above) = 0.5 * std::abs(step);
  }
  if (below < 0.0) below = std::min(0.5 * first_order_m, max_half_m);
  if (above < 0.0) above = std::min(0.5 * first_order_m, max_half_m);
  return {r - below, r + above};
}

void deposit(float* bins, std::size_t count, std::size_t stride, double start_m, double res_m,
             RangeInterval span, double energy) {
  // Bin units: bin k covers [k, k + 1).
  const double lo = (span.lo_m - start_m) / res_m + 0.5;
  const double hi = (span.hi_m - start_m) / res_m + 0.5;
  const double n = static_cast<double>(count);
  if (hi <= 0.0 || lo >= n) return;
  if (hi - lo < 1e-6) {
    bins[static_cast<std::size_t>(lo) * stride] += static_cast<float>(energy);
    return;
  }
  const double per_bin = energy / (hi - lo);
  const auto k0 = static_cast<std::size_t>(std::max(lo, 0.0));
  const auto k1 = static_cast<std::size_t>(std::min(hi, n - 1e-9));
  for (std::size_t k = k0; k <= k1; ++k) {
    const double kd = static_cast<double>(k);
    const double overlap = std::min(hi, kd + 1.0) - std::max(lo, kd);
    if (overlap > 0.0) bins[k * stride] += static_cast<float>(overlap * per_bin);
  }
}

void Quantizer::write(std::span<const float> intensity, SampleArray& array) const {
  array.set_format(bits == 8 ? SAMPLE_FORMAT_UINT8 : SAMPLE_FORMAT_UINT16);
  array.set_scale(scale());
  array.set_offset(0.0);
  array.set_unit("linear");
  std::string& data = *array.mutable_data();
  const std::size_t bytes = intensity.size() * (bits == 8 ? 1 : 2);
  data.resize(bytes);
  const double inv_scale = 1.0 / scale();
  const double top = max_count();
  auto* out = reinterpret_cast<unsigned char*>(data.data());
  for (std::size_t i = 0; i < intensity.size(); ++i) {
    const double counts =
        std::min(std::sqrt(std::max(static_cast<double>(intensity[i]), 0.0)) * inv_scale + 0.5, top);
    const auto v = static_cast<uint32_t>(counts);
    if (bits == 8) {
      out[i] = static_cast<unsigned char>(v);
    } else {  // little-endian
      out[2 * i] = static_cast<unsigned char>(v & 0xff);
      out[2 * i + 1] = static_cast<unsigned char>(v >> 8);
    }
  }
}

bool shadow_in_range(const Ray& ray, const RayHit& hit, const Seabed& seabed, double max_range_m) {
  if (ray.direction.z() <= 1e-4f) return false;  // level or rising: the ray never meets the seabed
  const Eigen::Vector3f p = ray.origin_m + ray.direction * hit.range_m;
  const double bed_z = seabed.depth_at(p.x(), p.y());
  if (!std::isfinite(bed_z)) return false;
  const double t = (bed_z - ray.origin_m.z()) / ray.direction.z();
  return t > hit.range_m && t <= max_range_m;
}

void SightingCollector::add(uint64_t object_id, uint32_t channel, double row, double column, double area_m2,
                            bool shadow) {
  auto it = std::find_if(seen_.begin(), seen_.end(),
                         [&](const Seen& s) { return s.id == object_id && s.channel == channel; });
  if (it == seen_.end()) {
    Seen s;
    s.id = object_id;
    s.channel = channel;
    s.row_min = s.row_max = row;
    s.column_min = s.column_max = column;
    seen_.push_back(s);
    it = seen_.end() - 1;
  }
  it->row_sum += row;
  it->column_sum += column;
  it->row_min = std::min(it->row_min, row);
  it->row_max = std::max(it->row_max, row);
  it->column_min = std::min(it->column_min, column);
  it->column_max = std::max(it->column_max, column);
  it->count += 1;
  it->area_m2 += area_m2;
  it->shadow = it->shadow || shadow;
  const auto cell_row = static_cast<uint64_t>(std::max(std::floor(row + 0.5), 0.0));
  const auto cell_column = static_cast<uint64_t>(std::max(std::floor(column + 0.5), 0.0));
  it->cells.push_back(cell_row << 32 | (cell_column & 0xffffffffULL));
}

namespace {

// The object's surface area: its mesh's, or an ellipsoid/box estimate from its extents.
double surface_area_m2(const WorldObject& o) {
  if (!o.mesh.triangles.empty()) return o.mesh.area_m2();
  const Eigen::Vector3d& s = o.size_m;
  if (o.shape == ObjectShape::kSphere) return std::numbers::pi * s.x() * s.x();
  return 2.0 * (s.x() * s.y() + s.y() * s.z() + s.z() * s.x());
}

}  // namespace

void SightingCollector::write(const SensorContext& ctx, const std::string& topic, const std::string& sensor,
                              const std::string& source_topic, const geo::Pose3& T_world_sensor) {
  message_.Clear();
  message_.set_stamp_ns(ctx.truth.stamp_ns);
  message_.set_frame_id(sensor);
  message_.set_sensor(sensor);
  message_.set_source_topic(source_topic);
  const geo::Pose3 T_sensor_world = T_world_sensor.inverse();
  for (Seen& s : seen_) {
    std::sort(s.cells.begin(), s.cells.end());
    const auto pixels = std::unique(s.cells.begin(), s.cells.end()) - s.cells.begin();
    const auto object = std::find_if(ctx.world.objects.begin(), ctx.world.objects.end(),
                                     [&](const WorldObject& o) { return o.id == s.id; });
    Sighting& out = *message_.add_sightings();
    out.set_object_id(s.id);
    ImageRegion& region = *out.mutable_image();
    region.set_row(s.row_sum / s.count);
    region.set_column(s.column_sum / s.count);
    region.set_row_min(s.row_min);
    region.set_row_max(s.row_max);
    region.set_column_min(s.column_min);
    region.set_column_max(s.column_max);
    region.set_channel(s.channel);
    region.set_pixel_count(static_cast<uint32_t>(pixels));  // distinct samples holding a hit
    out.set_shadow_visible(s.shadow);
    if (object != ctx.world.objects.end()) {
      const Eigen::Vector3d p_sensor = T_sensor_world * object->position_at(ctx.truth.t_s);
      out.set_range_m(p_sensor.norm());
      out.set_bearing_rad(std::atan2(p_sensor.y(), p_sensor.x()));
      const double area = surface_area_m2(*object);
      out.set_visible_fraction(area > 0.0 ? std::min(s.area_m2 / area, 1.0) : 0.0);
    }
  }
  ctx.out.write(topic, ctx.truth.stamp_ns, message_);
}

std::string sightings_topic(const std::string& topic) {
  return "/truth/seen/" + (topic.starts_with('/') ? topic.substr(1) : topic);
}

RangeErrors read_range_errors(Config& c, const RangeErrors& d) {
  RangeErrors e;
  e.sigma0_m = c.number("range_noise_m", d.sigma0_m, {.min = 0.0});
  e.sigma_fraction = c.number("range_noise_fraction", d.sigma_fraction, {.min = 0.0, .max = 1.0});
  e.outlier_probability = c.number("outlier_probability", d.outlier_probability, {.min = 0.0, .max = 1.0});
  e.beam_dropout_probability =
      c.number("beam_dropout_probability", d.beam_dropout_probability, {.min = 0.0, .max = 1.0});
  e.ping_dropout_probability =
      c.number("ping_dropout_probability", d.ping_dropout_probability, {.min = 0.0, .max = 1.0});
  return e;
}

}  // namespace auvkit::sim::sonar
