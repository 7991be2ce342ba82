// The simulated still camera (camera.h, docs/sim/camera.md).
//
// Rendering: the ray of every pixel is fixed in the camera frame, so it is computed once (undistorting the
// pixel's coordinates); a frame rotates the rays into the world, casts them in one batch and shades each
// hit with the lamp model of shade(). Appearance comes only from the world hit point (surface_albedo), so
// a surface point looks the same from every pose apart from the shading: what feature matching needs.
#include "sim/optical/camera.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/RawImage.pb.h"
#include "geo/mounting.h"

namespace auvkit::sim::optical {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

// --- Procedural appearance ------------------------------------------------------------------------------

// SplitMix64's finaliser: a cheap, well-mixed hash of a lattice point (Steele et al., "Fast splittable
// pseudorandom number generators", 2014).
uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xbf58476d1ce4e5b9ull;
  x ^= x >> 27;
  x *= 0x94d049bb133111ebull;
  x ^= x >> 31;
  return x;
}

uint64_t hash_cell(int64_t i, int64_t j, int64_t k, uint64_t salt) {
  return mix64(static_cast<uint64_t>(i) * 0x9e3779b97f4a7c15ull ^
               static_cast<uint64_t>(j) * 0xc2b2ae3d27d4eb4full ^
               static_cast<uint64_t>(k) * 0x165667b19e3779f9ull ^ salt);
}

// [0, 1) from the top 53 bits.
double unit(uint64_t h) { return static_cast<double>(h >> 11) * 0x1.0p-53; }

// Value noise in [0, 1]: hashed values at the integer lattice, interpolated trilinearly with smoothstep
// weights (continuous, so that neighbouring pixels are correlated and SIFT finds blobs at every octave).
double value_noise(const Eigen::Vector3d& q, uint64_t salt) {
  const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
  const auto ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy), iz = static_cast<int64_t>(fz);
  auto smooth = [](double t) { return t * t * (3.0 - 2.0 * t); };
  const double sx = smooth(q.x() - fx), sy = smooth(q.y() - fy), sz = smooth(q.z() - fz);
  double c[2][2];
  for (int dz = 0; dz < 2; ++dz) {
    for (int dy = 0; dy < 2; ++dy) {
      const double a = unit(hash_cell(ix, iy + dy, iz + dz, salt));
      const double b = unit(hash_cell(ix + 1, iy + dy, iz + dz, salt));
      c[dz][dy] = a + sx * (b - a);
    }
  }
  const double lo = c[0][0] + sy * (c[0][1] - c[0][0]);
  const double hi = c[1][0] + sy * (c[1][1] - c[1][0]);
  return lo + sz * (hi - lo);
}

// Sum of octaves, zero mean, amplitude about +-0.5: scales from 30 cm down to 2 cm (at 1.5 m a 60-degree
// 320-px camera has 5 mm pixels, so the finest octave spans about 4 pixels).
double fbm(const Eigen::Vector3d& p, uint64_t salt) {
  constexpr double kScale[] = {0.30, 0.12, 0.05, 0.02};
  constexpr double kAmplitude[] = {0.35, 0.30, 0.25, 0.22};
  double sum = 0.0;
  for (int o = 0; o < 4; ++o) sum += kAmplitude[o] * (value_noise(p / kScale[o], salt + 101 * o) - 0.5);
  return sum;
}

// Distance from v to the nearest multiple of `period`.
double to_grid(double v, double period) { return std::abs(v - period * std::round(v / period)); }

// Sparse spherical blobs, at most one per cubic cell of `cell_m`, kept inside its cell so only the cell
// holding p needs checking. A surface crossing a blob shows a disc. Returns the blob's albedo, or a
// negative value when p is in none.
double blob(const Eigen::Vector3d& p, double cell_m, double probability, uint64_t salt, bool barnacles) {
  const Eigen::Vector3d q = p / cell_m;
  const auto ix = static_cast<int64_t>(std::floor(q.x())), iy = static_cast<int64_t>(std::floor(q.y())),
             iz = static_cast<int64_t>(std::floor(q.z()));
  const uint64_t h = hash_cell(ix, iy, iz, salt);
  if (unit(h) >= probability) return -1.0;
  const double radius_m = cell_m * (0.08 + 0.17 * unit(mix64(h + 1)));
  const double margin = radius_m / cell_m;
  Eigen::Vector3d centre;
  for (int a = 0; a < 3; ++a) {
    const double u = unit(mix64(h + 2 + a));
    centre[a] = (static_cast<double>(a == 0   ? ix
                                     : a == 1 ? iy
                                              : iz) +
                 margin + u * (1.0 - 2.0 * margin)) *
                cell_m;
  }
  const double d = (p - centre).norm() / radius_m;
  if (d >= 1.0) return -1.0;
  const double kind = unit(mix64(h + 7));
  if (barnacles && kind < 0.6) return d > 0.45 ? 0.92 : 0.18;  // a barnacle: bright shell, dark opening
  return barnacles ? 0.05 + 0.12 * kind : 0.15 + 0.8 * kind;   // paint chip (dark) or pebble (any shade)
}

double structure_albedo(const Eigen::Vector3d& p) {
  // Weld seams between plates 2 m long (frames at constant x) and 1 m high (strakes at constant depth):
  // a dark groove with a bright bead either side.
  const double seam = std::min(to_grid(p.x(), 2.0), to_grid(p.z(), 1.0));
  if (seam < 0.005) return 0.12;
  if (seam < 0.012) return 0.85;
  const double b = blob(p, 0.10, 0.30, 0xb1a5ull, true);
  if (b >= 0.0) return b;
  return 0.5 + fbm(p, 0x4e11ull);
}

double seabed_albedo(const Eigen::Vector3d& p) {
  // Pebbles: discs in 7 cm horizontal cells (depth ignored, so they lie on any seabed slope).
  const Eigen::Vector3d flat(p.x(), p.y(), 0.5 * 0.07);
  const double b = blob(flat, 0.07, 0.25, 0x9eb1ull, false);
  if (b >= 0.0) return b;
  // Sand ripples: crests 15 cm apart running south-east, their phase bent by coarse noise.
  const double phase = 2.0 * std::numbers::pi * (0.866 * p.x() + 0.5 * p.y()) / 0.15 +
                       6.0 * (value_noise(p / 0.8, 0x5a4dull) - 0.5);
  return 0.55 + 0.12 * std::sin(phase) + 0.8 * fbm(p, 0x5eedull);
}

double object_albedo(const Eigen::Vector3d& p) {
  const double b = blob(p, 0.08, 0.30, 0x0b1eull, true);
  if (b >= 0.0) return b;
  return 0.45 + fbm(p, 0x0b3cull);
}

// --- The sensor ------------------------------------------------------------------------------------------

void set_timestamp(google::protobuf::Timestamp* out, uint64_t stamp_ns) {
  out->set_seconds(static_cast<int64_t>(stamp_ns / 1000000000ull));
  out->set_nanos(static_cast<int32_t>(stamp_ns % 1000000000ull));
}

class Camera final : public Sensor {
 public:
  Camera(const std::string& name, const geo::SensorMounting& mounting, double rate_hz, Rng rng,
         const CameraOptions& o)
      : Sensor(name, mounting, rate_hz, rng),
        o_(o),
        topic_("/camera/" + name + "/raw"),  // the catalog's RawImage topic (docs/format.md)
        calibration_topic_("/camera/" + name + "/calibration") {
    const PinholeModel& m = o_.model;
    const auto pixels = static_cast<std::size_t>(m.width) * static_cast<std::size_t>(m.height);
    dir_.reserve(pixels);
    for (int v = 0; v < m.height; ++v) {
      for (int u = 0; u < m.width; ++u) {
        const auto ray = m.pixel_ray(Eigen::Vector2d(static_cast<double>(u), static_cast<double>(v)));
        if (!ray) {
          throw core::UsageError("camera " + name + ": pixel (" + std::to_string(u) + ", " +
                                 std::to_string(v) +
                                 ") cannot be undistorted: the distortion folds inside the image");
        }
        dir_.push_back(ray->cast<float>());
      }
    }
    rays_.resize(pixels);
    hits_.resize(pixels);
    haze_open_ = open_water(o_);

    image_.set_frame_id(name);
    image_.set_width(static_cast<uint32_t>(m.width));
    image_.set_height(static_cast<uint32_t>(m.height));
    image_.set_encoding("mono8");
    image_.set_step(static_cast<uint32_t>(m.width));
    image_.mutable_data()->assign(pixels, '\0');

    calibration_.set_frame_id(name);
    calibration_.set_width(static_cast<uint32_t>(m.width));
    calibration_.set_height(static_cast<uint32_t>(m.height));
    calibration_.set_distortion_model("plumb_bob");
    for (double d : {m.k1, m.k2, m.p1, m.p2, m.k3}) calibration_.add_d(d);
    for (double k : {m.fx, 0.0, m.cx, 0.0, m.fy, m.cy, 0.0, 0.0, 1.0}) calibration_.add_k(k);
    for (double r : {1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}) calibration_.add_r(r);
    // A monocular camera's P is K with a zero fourth column (ROS CameraInfo).
    for (double p : {m.fx, 0.0, m.cx, 0.0, 0.0, m.fy, m.cy, 0.0, 0.0, 0.0, 1.0, 0.0}) calibration_.add_p(p);
  }

  std::vector<std::string> topics() const override { return {topic_, calibration_topic_}; }

  void sample(const SensorContext& ctx) override {
    const geo::Pose3 T_world_camera = sensor_pose(ctx.truth);
    const Eigen::Matrix3f R_world_camera = T_world_camera.q.toRotationMatrix().cast<float>();
    const Eigen::Vector3f origin = T_world_camera.p_m.cast<float>();
    const auto max_range = static_cast<float>(o_.max_range_m);
    for (std::size_t k = 0; k < rays_.size(); ++k) {
      rays_[k].origin_m = origin;
      rays_[k].direction = R_world_camera * dir_[k];
      rays_[k].max_range_m = max_range;
    }
    ctx.caster.cast(rays_, hits_);

    char* data = image_.mutable_data()->data();
    for (std::size_t k = 0; k < rays_.size(); ++k) {
      const RayHit& hit = hits_[k];
      double value = haze_open_;
      // The sea surface seen from below reflects almost none of the lamp's light back: open water.
      if (hit.hit() && hit.kind != HitKind::kSurface) {
        const Eigen::Vector3d p =
            origin.cast<double>() + static_cast<double>(hit.range_m) * rays_[k].direction.cast<double>();
        const double cos_incidence = std::max(0.0f, -hit.normal.dot(rays_[k].direction));
        value = shade(o_, surface_albedo(p, hit.kind), cos_incidence, hit.range_m);
      }
      if (o_.read_noise > 0.0) value += o_.read_noise * rng().normal();
      data[k] = static_cast<char>(static_cast<uint8_t>(std::clamp(std::lround(255.0 * value), 0l, 255l)));
    }
    set_timestamp(image_.mutable_timestamp(), ctx.truth.stamp_ns);
    set_timestamp(calibration_.mutable_timestamp(), ctx.truth.stamp_ns);
    ctx.out.write(topic_, ctx.truth.stamp_ns, image_);
    ctx.out.write(calibration_topic_, ctx.truth.stamp_ns, calibration_);
  }

 private:
  CameraOptions o_;
  std::string topic_, calibration_topic_;
  std::vector<Eigen::Vector3f> dir_;  // per pixel, row-major: the unit ray in the camera frame
  std::vector<Ray> rays_;
  std::vector<RayHit> hits_;
  double haze_open_ = 0.0;
  foxglove::RawImage image_;
  foxglove::CameraCalibration calibration_;
};

std::unique_ptr<Sensor> make_camera_from_config(Config& c, const std::string& name,
                                                const geo::SensorMounting& mounting, double rate_hz,
                                                const SensorBuildContext& build) {
  CameraOptions o;
  PinholeModel& m = o.model;
  m.width = static_cast<int>(c.integer("width", 320, {.min = 2, .max = 4096}));
  m.height = static_cast<int>(c.integer("height", 240, {.min = 2, .max = 4096}));
  if (c.has("fx") && c.has("horizontal_fov_deg")) c.fail("fx", "give fx or horizontal_fov_deg, not both");
  const double fov_deg =
      c.number("horizontal_fov_deg", 60.0, {.min = 0.0, .max = 170.0, .min_exclusive = true});
  m.fx = c.number("fx", PinholeModel::focal_from_fov(m.width, fov_deg * kDeg),
                  {.min = 0.0, .min_exclusive = true});
  m.fy = c.number("fy", m.fx, {.min = 0.0, .min_exclusive = true});
  m.cx = c.number("cx", 0.5 * (m.width - 1));
  m.cy = c.number("cy", 0.5 * (m.height - 1));
  m.k1 = c.number("k1", m.k1);
  m.k2 = c.number("k2", m.k2);
  m.p1 = c.number("p1", m.p1);
  m.p2 = c.number("p2", m.p2);
  m.k3 = c.number("k3", m.k3);
  o.max_range_m = c.number("max_range_m", o.max_range_m, {.min = 0.0, .min_exclusive = true});
  o.attenuation_per_m = c.number("attenuation_per_m", o.attenuation_per_m, {.min = 0.0});
  o.gain = c.number("gain", o.gain, {.min = 0.0, .min_exclusive = true});
  o.backscatter = c.number("backscatter", o.backscatter, {.min = 0.0, .max = 1.0});
  o.read_noise = c.number("read_noise", o.read_noise, {.min = 0.0, .max = 1.0});
  c.finish();
  if (auto error = o.check()) throw core::InputError(c.file(), std::nullopt, c.path() + ": " + *error);
  // The scenario's angles orient the viewing direction as a forward-starboard-down frame; the sensor
  // frame is the optical frame within it.
  geo::SensorMounting optical = mounting;
  optical.q_body_sensor = (mounting.q_body_sensor * geo::q_fsd_optical()).normalized();
  return make_camera(name, optical, rate_hz, Rng::stream(build.seed, "camera/" + name), o);
}

std::string describe(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

// --- PinholeModel ----------------------------------------------------------------------------------------

Eigen::Vector2d PinholeModel::distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

namespace {
// d distort / d (x, y), from differentiating the plumb_bob formula (g = d radial / d r^2).
Eigen::Matrix2d distortion_jacobian(const PinholeModel& m, const Eigen::Vector2d& xy) {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (m.k1 + r2 * (m.k2 + r2 * m.k3));
  const double g = m.k1 + r2 * (2.0 * m.k2 + 3.0 * r2 * m.k3);
  Eigen::Matrix2d J;
  J(0, 0) = radial + 2.0 * x * x * g + 2.0 * m.p1 * y + 6.0 * m.p2 * x;
  J(0, 1) = 2.0 * x * y * g + 2.0 * m.p1 * x + 2.0 * m.p2 * y;
  J(1, 0) = J(0, 1);
  J(1, 1) = radial + 2.0 * y * y * g + 6.0 * m.p1 * y + 2.0 * m.p2 * x;
  return J;
}
}  // namespace

std::optional<Eigen::Vector2d> PinholeModel::undistort(const Eigen::Vector2d& xy_distorted) const {
  // Newton's method with step halving (OpenCV's fixed-point iteration diverges for strong distortion).
  Eigen::Vector2d xy = xy_distorted;
  Eigen::Vector2d residual = distort(xy) - xy_distorted;
  for (int it = 0; it < 100; ++it) {
    if (residual.lpNorm<Eigen::Infinity>() < 1e-12) {
      if (distortion_jacobian(*this, xy).determinant() <= 0.0) return std::nullopt;
      return xy;
    }
    const Eigen::Matrix2d J = distortion_jacobian(*this, xy);
    if (!(std::abs(J.determinant()) > 1e-12)) return std::nullopt;
    const Eigen::Vector2d step = J.inverse() * residual;
    double scale = 1.0;
    for (int halving = 0; halving < 30; ++halving, scale *= 0.5) {
      const Eigen::Vector2d trial = xy - scale * step;
      const Eigen::Vector2d trial_residual = distort(trial) - xy_distorted;
      if (trial_residual.norm() < residual.norm()) {
        xy = trial;
        residual = trial_residual;
        break;
      }
    }
    if (scale < 1e-8) return std::nullopt;
  }
  if (residual.lpNorm<Eigen::Infinity>() < 1e-12 && distortion_jacobian(*this, xy).determinant() > 0.0)
    return xy;
  return std::nullopt;
}

std::optional<Eigen::Vector2d> PinholeModel::project(const Eigen::Vector3d& p_camera_m) const {
  if (!(p_camera_m.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d xy = p_camera_m.head<2>() / p_camera_m.z();
  if (distortion_jacobian(*this, xy).determinant() <= 0.0) return std::nullopt;
  const Eigen::Vector2d d = distort(xy);
  return Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
}

std::optional<Eigen::Vector3d> PinholeModel::pixel_ray(const Eigen::Vector2d& uv) const {
  const auto xy = undistort({(uv.x() - cx) / fx, (uv.y() - cy) / fy});
  if (!xy) return std::nullopt;
  return Eigen::Vector3d(xy->x(), xy->y(), 1.0).normalized();
}

double PinholeModel::focal_from_fov(int width, double horizontal_fov_rad) {
  return 0.5 * width / std::tan(0.5 * horizontal_fov_rad);
}

// --- CameraOptions ---------------------------------------------------------------------------------------

std::optional<std::string> CameraOptions::check() const {
  const PinholeModel& m = model;
  auto bad = [](const std::string& field, double v, const std::string& rule) {
    return "camera." + field + " = " + describe(v) + ", " + rule;
  };
  if (m.width < 2 || m.width > 4096) return bad("width", m.width, "must be in [2, 4096]");
  if (m.height < 2 || m.height > 4096) return bad("height", m.height, "must be in [2, 4096]");
  if (!(m.fx > 0.0) || !std::isfinite(m.fx)) return bad("fx", m.fx, "must be finite and > 0");
  if (!(m.fy > 0.0) || !std::isfinite(m.fy)) return bad("fy", m.fy, "must be finite and > 0");
  const std::pair<const char*, double> finite[] = {{"cx", m.cx}, {"cy", m.cy}, {"k1", m.k1}, {"k2", m.k2},
                                                   {"p1", m.p1}, {"p2", m.p2}, {"k3", m.k3}};
  for (const auto& [field, v] : finite) {
    if (!std::isfinite(v)) return bad(field, v, "must be finite");
  }
  if (!(max_range_m > 0.0) || !std::isfinite(max_range_m))
    return bad("max_range_m", max_range_m, "must be > 0");
  if (!(attenuation_per_m >= 0.0) || !std::isfinite(attenuation_per_m))
    return bad("attenuation_per_m", attenuation_per_m, "must be >= 0");
  if (!(gain > 0.0) || !std::isfinite(gain)) return bad("gain", gain, "must be finite and > 0");
  if (!(backscatter >= 0.0 && backscatter <= 1.0))
    return bad("backscatter", backscatter, "must be in [0, 1]");
  if (!(read_noise >= 0.0 && read_noise <= 1.0)) return bad("read_noise", read_noise, "must be in [0, 1]");

  // The lens must not fold inside the image: the border pixels must undistort, and the radial factor
  // r (1 + k1 r^2 + k2 r^4 + k3 r^6) must grow from the centre out to the farthest of them.
  const std::string coefficients = " (k1 " + describe(m.k1) + ", k2 " + describe(m.k2) + ", p1 " +
                                   describe(m.p1) + ", p2 " + describe(m.p2) + ", k3 " + describe(m.k3) + ")";
  const double us[] = {0.0, 0.5 * (m.width - 1), m.width - 1.0};
  const double vs[] = {0.0, 0.5 * (m.height - 1), m.height - 1.0};
  double r_max = 0.0;
  for (double u : us) {
    for (double v : vs) {
      const auto xy = m.undistort({(u - m.cx) / m.fx, (v - m.cy) / m.fy});
      if (!xy) {
        return "camera distortion" + coefficients + " cannot be inverted at pixel (" + describe(u) + ", " +
               describe(v) + "): the lens model folds inside the image";
      }
      r_max = std::max(r_max, xy->norm());
    }
  }
  for (int i = 1; i <= 256; ++i) {
    const double r2 = std::pow(r_max * i / 256.0, 2);
    if (1.0 + r2 * (3.0 * m.k1 + r2 * (5.0 * m.k2 + 7.0 * r2 * m.k3)) <= 0.0) {
      return "camera distortion" + coefficients +
             " folds inside the image (the radial factor stops growing at " + describe(std::sqrt(r2)) +
             " of the " + describe(r_max) + " normalised radius the corners need)";
    }
  }
  return std::nullopt;
}

// --- Appearance and shading ------------------------------------------------------------------------------

double surface_albedo(const Eigen::Vector3d& p_world_m, HitKind kind) {
  double a = 0.0;
  switch (kind) {
    case HitKind::kStructure:
      a = structure_albedo(p_world_m);
      break;
    case HitKind::kSeabed:
      a = seabed_albedo(p_world_m);
      break;
    case HitKind::kObject:
      a = object_albedo(p_world_m);
      break;
    case HitKind::kNone:
    case HitKind::kSurface:
      return 0.0;
  }
  return std::clamp(a, 0.02, 1.0);
}

double shade(const CameraOptions& o, double albedo, double cos_incidence, double range_m) {
  const double r = std::max(range_m, 0.05);  // the lamp is not a point closer than 5 cm
  const double transmission = std::exp(-2.0 * o.attenuation_per_m * r);
  return o.gain * albedo * cos_incidence / (r * r) * transmission + o.backscatter * (1.0 - transmission);
}

double open_water(const CameraOptions& o) {
  return o.backscatter * (1.0 - std::exp(-2.0 * o.attenuation_per_m * o.max_range_m));
}

std::unique_ptr<Sensor> make_camera(const std::string& name, const geo::SensorMounting& mounting_optical,
                                    double rate_hz, Rng rng, const CameraOptions& options) {
  if (auto error = options.check()) throw core::UsageError("camera " + name + ": " + *error);
  return std::make_unique<Camera>(name, mounting_optical, rate_hz, rng, options);
}

std::vector<SensorType> optical_sensor_types() {
  return {{"camera", 1.0,
           "still camera, pinhole + plumb_bob, lamp-lit: foxglove.RawImage mono8 on /camera/<name>/raw and "
           "CameraCalibration on /camera/<name>/calibration",
           make_camera_from_config}};
}

}  // namespace auvkit::sim::optical
