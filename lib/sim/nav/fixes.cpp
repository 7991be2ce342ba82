// Absolute position fixes: GNSS at the surface, USBL from a transceiver, LBL from surveyed beacons.
//
// GNSS:  p = p_antenna + (e_n, e_e, e_d), each an error model (error_model.h); only while the antenna's
//        depth z < surface_depth_m. Latitude/longitude/height through geo::LocalFrame(world origin).
// USBL:  d = p_transponder - p_transceiver,  R = |d|,  az = atan2(d_e, d_n),  el = atan2(d_d, |d_ne|)
//        R~ = e_r(R), az~ = e_a(az), el~ = e_a(el),  p~ = p_transceiver + R~ (cos el~ cos az~,
//        cos el~ sin az~, sin el~); cov = J diag(s_r^2, s_a^2, s_a^2) J^T, J = dp/d(R, az, el).
//        The angle error gives a lateral error ~ R s_a: the error grows with the slant range.
// LBL:   r_i = e_r(|p_transponder - b_i|) (+ a multipath outlier, always longer), fix by
//        multilaterate_at_depth with depth = z + N(0, s_d^2) when >= 3 beacons answer.
// Two-way travel times are 2 R / c with World::sound_speed_mps (the turn-around time is not modelled).
#include <algorithm>
#include <cmath>
#include <deque>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "geo/geodetic.h"
#include "geo/rotation.h"
#include "sim/nav/error_model.h"
#include "sim/nav/nav_common.h"
#include "sim/nav/nav_models.h"

namespace auvkit::sim::nav {

std::optional<Multilateration> multilaterate_at_depth(const std::vector<Eigen::Vector3d>& beacons_m,
                                                      const std::vector<double>& ranges_m, double depth_m,
                                                      double range_stddev_m,
                                                      const Eigen::Vector2d& initial_m) {
  if (beacons_m.size() < 3 || beacons_m.size() != ranges_m.size()) return std::nullopt;
  Eigen::Vector2d p = initial_m;
  Multilateration out;
  Eigen::Matrix2d normal = Eigen::Matrix2d::Zero();
  bool converged = false;
  for (int it = 1; it <= 50 && !converged; ++it) {
    normal.setZero();
    Eigen::Vector2d rhs = Eigen::Vector2d::Zero();
    for (std::size_t i = 0; i < beacons_m.size(); ++i) {
      const Eigen::Vector3d d(p.x() - beacons_m[i].x(), p.y() - beacons_m[i].y(), depth_m - beacons_m[i].z());
      const double predicted = d.norm();
      if (predicted < 1e-9) continue;
      //   f_i = |p - b_i| - r_i,   df_i/dp = (p - b_i)_ne^T / |p - b_i|
      const Eigen::Vector2d j = d.head<2>() / predicted;
      normal += j * j.transpose();
      rhs -= j * (predicted - ranges_m[i]);
    }
    if (std::fabs(normal.determinant()) < 1e-9) return std::nullopt;
    const Eigen::Vector2d step = normal.ldlt().solve(rhs);
    p += step;
    out.iterations = it;
    converged = step.norm() < 1e-7;
  }
  if (!converged) return std::nullopt;
  out.position_m = Eigen::Vector3d(p.x(), p.y(), depth_m);
  out.horizontal_covariance = range_stddev_m * range_stddev_m * normal.inverse();
  return out;
}

namespace {

geo::LocalFrame world_frame(const World& world) {
  return geo::LocalFrame({world.origin_latitude_deg, world.origin_longitude_deg, 0.0});
}

void set_position(PositionFix& m, const World& world, const Eigen::Vector3d& p_world_m, bool with_height) {
  const geo::GeodeticPoint g = world_frame(world).to_geodetic(p_world_m);
  m.set_latitude_deg(g.lat_deg);
  m.set_longitude_deg(g.lon_deg);
  if (with_height) m.set_height_m(g.height_m);
}

// A unit vector in a uniformly random direction (outlier offsets).
Eigen::Vector3d random_direction(Rng& rng, bool horizontal) {
  if (horizontal) {
    const double a = rng.uniform(0.0, 2.0 * std::numbers::pi);
    return {std::cos(a), std::sin(a), 0.0};
  }
  Eigen::Vector3d v(rng.normal(), rng.normal(), rng.normal());
  return v.norm() > 1e-12 ? Eigen::Vector3d(v.normalized()) : Eigen::Vector3d::UnitX();
}

// ---- GNSS ------------------------------------------------------------------------------------------

struct GnssOptions {
  std::string topic = "/nav/fix";
  double surface_depth_m = 0.3;
  ErrorModelOptions horizontal{.noise_stddev = 1.0, .bias_stddev = 0.5, .bias_tau_s = 60.0};
  ErrorModelOptions vertical{.noise_stddev = 2.0};
  double outlier_probability = 0.0;
  double outlier_magnitude_m = 0.0;
  PositionFix::FixType fix_type = PositionFix::FIX_SINGLE;
  uint32_t satellites = 10;
  double hdop = 0.9;
  double correction_age_s = 0.0;
  double dropout_probability = 0.0;
};

class Gnss final : public Sensor {
 public:
  Gnss(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, const GnssOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng),
        o_(o),
        north_(o.horizontal),
        east_(o.horizontal),
        down_(o.vertical) {}

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    const Eigen::Vector3d p_antenna = sensor_pose(truth).p_m;
    // Radio does not go through water: no fix with the antenna submerged.
    if (p_antenna.z() >= o_.surface_depth_m) return;
    if (dropped(rng(), o_.dropout_probability)) return;
    Eigen::Vector3d p(north_.apply(p_antenna.x(), truth.t_s, rng()),
                      east_.apply(p_antenna.y(), truth.t_s, rng()),
                      down_.apply(p_antenna.z(), truth.t_s, rng()));
    if (rng().uniform() < o_.outlier_probability) p += o_.outlier_magnitude_m * random_direction(rng(), true);

    PositionFix m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(name());
    m.set_sensor(name());
    m.set_source(PositionFix::SOURCE_GNSS);
    m.set_fix_type(o_.fix_type);
    set_position(m, ctx.world, p, true);
    const double sh = north_.stddev(), sv = down_.stddev();
    set_covariance(m.mutable_covariance_ned(), Eigen::Vector3d(sh * sh, sh * sh, sv * sv).asDiagonal());
    m.set_satellites(o_.satellites);
    m.set_hdop(o_.hdop);
    m.set_correction_age_s(o_.correction_age_s);
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  GnssOptions o_;
  ScalarError north_, east_, down_;
};

// ---- USBL ------------------------------------------------------------------------------------------

struct UsblOptions {
  std::string topic = "/nav/fix";
  std::string transceiver_id = "ship";
  Eigen::Vector3d transceiver_m{0.0, 0.0, 2.0};
  double max_range_m = 3000.0;
  ErrorModelOptions range{.noise_stddev = 0.1};
  ErrorModelOptions angle{.noise_stddev = 0.005};  // rad: 0.5 % of the slant range across the line of sight
  double outlier_probability = 0.0;
  double outlier_magnitude_m = 0.0;
  bool delay_publication = false;
  double processing_delay_s = 0.0;
  double dropout_probability = 0.0;
};

class Usbl final : public Sensor {
 public:
  Usbl(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, const UsblOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng),
        o_(o),
        range_(o.range),
        azimuth_(o.angle),
        elevation_(o.angle) {}

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    // Fixes whose publication time has come, in the order they were measured.
    while (!pending_.empty() && pending_.front().publish_t_s <= truth.t_s) {
      ctx.out.write(o_.topic, pending_.front().fix.stamp_ns(), pending_.front().fix);
      pending_.pop_front();
    }
    const Eigen::Vector3d d = sensor_pose(truth).p_m - o_.transceiver_m;
    const double slant = d.norm();
    if (slant > o_.max_range_m) return;
    if (dropped(rng(), o_.dropout_probability)) return;

    const double az = std::atan2(d.y(), d.x());
    const double el = std::atan2(d.z(), d.head<2>().norm());
    const double r_m = range_.apply(slant, truth.t_s, rng());
    const double az_m = azimuth_.apply(az, truth.t_s, rng());
    const double el_m = elevation_.apply(el, truth.t_s, rng());
    const Eigen::Vector3d u(std::cos(el_m) * std::cos(az_m), std::cos(el_m) * std::sin(az_m), std::sin(el_m));
    Eigen::Vector3d p = o_.transceiver_m + r_m * u;
    if (rng().uniform() < o_.outlier_probability)
      p += o_.outlier_magnitude_m * random_direction(rng(), false);

    //   J = [dp/dR, dp/daz, dp/del] at the measured point
    Eigen::Matrix3d J;
    J.col(0) = u;
    J.col(1) = r_m * Eigen::Vector3d(-std::cos(el_m) * std::sin(az_m), std::cos(el_m) * std::cos(az_m), 0.0);
    J.col(2) = r_m * Eigen::Vector3d(-std::sin(el_m) * std::cos(az_m), -std::sin(el_m) * std::sin(az_m),
                                     std::cos(el_m));
    const Eigen::Vector3d var(std::pow(range_.stddev(), 2), std::pow(azimuth_.stddev(), 2),
                              std::pow(elevation_.stddev(), 2));
    const Eigen::Matrix3d cov = J * var.asDiagonal() * J.transpose();

    PositionFix m;
    m.set_stamp_ns(truth.stamp_ns);  // time of validity: the reply, not its arrival on the ship
    m.set_frame_id(name());
    m.set_sensor(name());
    m.set_source(PositionFix::SOURCE_USBL);
    m.set_fix_type(PositionFix::FIX_ACOUSTIC);
    set_position(m, ctx.world, p, false);
    m.set_depth_m(p.z());
    set_covariance(m.mutable_covariance_ned(), cov);
    BeaconRange* br = m.add_ranges();
    br->set_beacon_id(o_.transceiver_id);
    br->set_range_m(r_m);
    br->set_two_way_travel_time_s(2.0 * r_m / ctx.world.sound_speed_mps);
    set_vector(br->mutable_beacon_position_m(), o_.transceiver_m);
    br->set_valid(true);
    if (!o_.delay_publication) {
      ctx.out.write(o_.topic, truth.stamp_ns, m);
      return;
    }
    // The reply reaches the ship after R / c, then the processing delay.
    pending_.push_back({truth.t_s + slant / ctx.world.sound_speed_mps + o_.processing_delay_s, std::move(m)});
  }

 private:
  struct Pending {
    double publish_t_s;
    PositionFix fix;
  };
  UsblOptions o_;
  ScalarError range_, azimuth_, elevation_;
  std::deque<Pending> pending_;
};

// ---- LBL -------------------------------------------------------------------------------------------

struct Beacon {
  std::string id;
  Eigen::Vector3d position_m;
};

struct LblOptions {
  std::string topic = "/nav/fix";
  std::vector<Beacon> beacons;
  double max_range_m = 2000.0;
  bool line_of_sight = true;
  ErrorModelOptions range{.noise_stddev = 0.1};
  double outlier_probability = 0.0;
  double outlier_magnitude_m = 0.0;
  double beacon_dropout_probability = 0.0;
  double depth_stddev_m = 0.05;
  double dropout_probability = 0.0;
};

class Lbl final : public Sensor {
 public:
  Lbl(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, const LblOptions& o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng), o_(o) {
    for (std::size_t i = 0; i < o_.beacons.size(); ++i) range_.emplace_back(o_.range);
  }

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    if (dropped(rng(), o_.dropout_probability)) return;
    const Eigen::Vector3d p = sensor_pose(truth).p_m;
    const std::size_t n = o_.beacons.size();

    // A beacon is heard when within range and not hidden behind the seabed or a structure.
    std::vector<double> truth_range(n);
    std::vector<Ray> rays(n);
    std::vector<RayHit> hits(n);
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector3d d = o_.beacons[i].position_m - p;
      truth_range[i] = d.norm();
      rays[i].origin_m = p.cast<float>();
      rays[i].direction =
          d.norm() > 1e-9 ? Eigen::Vector3f(d.normalized().cast<float>()) : Eigen::Vector3f::UnitZ();
      // Stop 1 m short so the seabed the beacon stands on does not hide it.
      rays[i].max_range_m = static_cast<float>(std::max(0.0, truth_range[i] - 1.0));
    }
    if (o_.line_of_sight) ctx.caster.cast(rays, hits);

    PositionFix m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(name());
    m.set_sensor(name());
    m.set_source(PositionFix::SOURCE_LBL);
    std::vector<Eigen::Vector3d> used_beacons;
    std::vector<double> used_ranges;
    for (std::size_t i = 0; i < n; ++i) {
      const bool lost = dropped(rng(), o_.beacon_dropout_probability);
      const bool heard = !lost && truth_range[i] <= o_.max_range_m && !(o_.line_of_sight && hits[i].hit());
      BeaconRange* br = m.add_ranges();
      br->set_beacon_id(o_.beacons[i].id);
      set_vector(br->mutable_beacon_position_m(), o_.beacons[i].position_m);
      br->set_valid(heard);
      if (!heard) continue;
      double r = range_[i].apply(truth_range[i], truth.t_s, rng());
      // Multipath: the reflected path is always the longer one.
      if (rng().uniform() < o_.outlier_probability) r += o_.outlier_magnitude_m;
      br->set_range_m(r);
      br->set_two_way_travel_time_s(2.0 * r / ctx.world.sound_speed_mps);
      used_beacons.push_back(o_.beacons[i].position_m);
      used_ranges.push_back(r);
    }
    const double depth = p.z() + o_.depth_stddev_m * rng().normal();
    std::optional<Multilateration> fix;
    if (used_beacons.size() >= 3) {
      Eigen::Vector2d start = Eigen::Vector2d::Zero();
      for (const auto& b : used_beacons) start += b.head<2>() / static_cast<double>(used_beacons.size());
      if (last_fix_) start = *last_fix_;
      fix = multilaterate_at_depth(used_beacons, used_ranges, depth, range_.front().stddev(), start);
    }
    if (fix) {
      last_fix_ = fix->position_m.head<2>();
      m.set_fix_type(PositionFix::FIX_ACOUSTIC);
      set_position(m, ctx.world, fix->position_m, false);
      m.set_depth_m(depth);
      Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
      cov.topLeftCorner<2, 2>() = fix->horizontal_covariance;
      cov(2, 2) = o_.depth_stddev_m * o_.depth_stddev_m;
      set_covariance(m.mutable_covariance_ned(), cov);
    } else {
      m.set_fix_type(PositionFix::FIX_NONE);
    }
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  LblOptions o_;
  std::vector<ScalarError> range_;
  std::optional<Eigen::Vector2d> last_fix_;
};

PositionFix::FixType parse_fix_type(const std::string& s) {
  if (s == "dgnss") return PositionFix::FIX_DGNSS;
  if (s == "rtk_float") return PositionFix::FIX_RTK_FLOAT;
  if (s == "rtk_fixed") return PositionFix::FIX_RTK_FIXED;
  if (s == "ppp") return PositionFix::FIX_PPP;
  return PositionFix::FIX_SINGLE;
}

}  // namespace

SensorType gnss_type() {
  return {
      "gnss", 1.0, "GNSS receiver: fixes only with the antenna at the surface, noise, drifting bias, HDOP",
      [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
         const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
        GnssOptions o;
        o.topic = read_topic(c, o.topic);
        o.surface_depth_m = c.number("surface_depth_m", o.surface_depth_m);
        o.horizontal = read_error_model(c, "horizontal_", "_m", 1.0, o.horizontal, false, false);
        o.vertical = read_error_model(c, "vertical_", "_m", 1.0, o.vertical, false, false);
        o.outlier_probability = c.number("outlier_probability", 0.0, kProbability);
        o.outlier_magnitude_m = c.number("outlier_magnitude_m", 0.0, kNonNegative);
        o.fix_type = parse_fix_type(
            c.choice("fix_type", "single", {"single", "dgnss", "rtk_float", "rtk_fixed", "ppp"}));
        o.satellites = static_cast<uint32_t>(c.integer("satellites", o.satellites, {.min = 0, .max = 200}));
        o.hdop = c.number("hdop", o.hdop, kNonNegative);
        o.correction_age_s = c.number("correction_age_s", 0.0, kNonNegative);
        o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
        c.finish();
        return std::make_unique<Gnss>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
      }};
}

SensorType usbl_type() {
  return {"usbl", 1.0,
          "USBL fix from a transceiver: range and angle noise (error grows with range), latency, outliers",
          [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
             const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
            const double deg = std::numbers::pi / 180.0;
            UsblOptions o;
            o.topic = read_topic(c, o.topic);
            o.transceiver_id = c.string("transceiver_id", o.transceiver_id);
            o.transceiver_m = c.vector3("transceiver_position_m", o.transceiver_m);
            o.max_range_m = c.number("max_range_m", o.max_range_m, kPositive);
            o.range = read_error_model(c, "range_", "_m", 1.0, o.range, true, false);
            o.angle = read_error_model(c, "angle_", "_deg", deg, o.angle, false, false);
            o.outlier_probability = c.number("outlier_probability", 0.0, kProbability);
            o.outlier_magnitude_m = c.number("outlier_magnitude_m", 0.0, kNonNegative);
            o.delay_publication = c.boolean("delay_publication", false);
            o.processing_delay_s = c.number("processing_delay_s", 0.0, kNonNegative);
            o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
            c.finish();
            return std::make_unique<Usbl>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
          }};
}

SensorType lbl_type() {
  return {"lbl", 0.5, "LBL: ranges to surveyed beacons (line of sight, multipath) and a multilateration fix",
          [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
             const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
            LblOptions o;
            o.topic = read_topic(c, o.topic);
            for (auto& b : c.children("beacons")) {
              Beacon beacon;
              beacon.id = b.string("id", "beacon" + std::to_string(o.beacons.size() + 1));
              if (!b.has("position_m")) b.fail("position_m", "required [north, east, down] is missing");
              beacon.position_m = b.vector3("position_m", Eigen::Vector3d::Zero());
              b.finish();
              o.beacons.push_back(beacon);
            }
            if (o.beacons.empty())
              c.fail("beacons", "at least one beacon {\"id\", \"position_m\"} is required");
            o.max_range_m = c.number("max_range_m", o.max_range_m, kPositive);
            o.line_of_sight = c.boolean("line_of_sight", true);
            o.range = read_error_model(c, "range_", "_m", 1.0, o.range, true, false);
            o.outlier_probability = c.number("outlier_probability", 0.0, kProbability);
            o.outlier_magnitude_m = c.number("outlier_magnitude_m", 0.0, kNonNegative);
            o.beacon_dropout_probability = c.number("beacon_dropout_probability", 0.0, kProbability);
            o.depth_stddev_m = c.number("depth_stddev_m", o.depth_stddev_m, kNonNegative);
            o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
            c.finish();
            return std::make_unique<Lbl>(name, mounting, rate_hz, Rng::stream(build.seed, name), o);
          }};
}

}  // namespace auvkit::sim::nav
