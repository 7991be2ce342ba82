// Doppler velocity log: a Janus array of beams cast into the world; bottom, hull or water track.
//
// Each beam i with unit vector d_i (DVL frame) measures the velocity of the DVL's origin relative to
// what the beam hit, projected on the beam:
//   v_dvl = R_dvl_body (v_body + w x r_lever)                       (rigid-body velocity of the origin)
//   b_i   = d_i . (v_dvl - R_dvl_world v_target) + e_i             (v_target: 0 for seabed and structures,
//                                                                     the drift of an object, the current
//                                                                     in water track)
//   e_i   ~ error model (error_model.h) with white noise sigma_i = sqrt(s0^2 + (k |v_rel|)^2)
// and the 3-D velocity is the weighted least-squares solution over the valid beams
// (solve_beam_velocities). Altitude = mean over bottom beams of range_i * (R_world_dvl d_i).z.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>

#include "auvkit/nav.pb.h"
#include "geo/rotation.h"
#include "sim/nav/error_model.h"
#include "sim/nav/nav_common.h"
#include "sim/nav/nav_models.h"

namespace auvkit::sim::nav {

std::vector<Eigen::Vector3d> janus_beam_directions(int count, double beam_angle_rad,
                                                   double azimuth_offset_rad) {
  std::vector<Eigen::Vector3d> out;
  for (int i = 0; i < count; ++i) {
    const double phi = azimuth_offset_rad + i * 2.0 * std::numbers::pi / count;
    out.emplace_back(std::sin(beam_angle_rad) * std::cos(phi), std::sin(beam_angle_rad) * std::sin(phi),
                     std::cos(beam_angle_rad));
  }
  return out;
}

std::optional<DvlSolution> solve_beam_velocities(const std::vector<Eigen::Vector3d>& directions,
                                                 const std::vector<double>& beam_velocity_mps,
                                                 const std::vector<double>& beam_stddev_mps) {
  if (directions.size() < 3) return std::nullopt;
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();  // D^T W D
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();     // D^T W b
  for (std::size_t i = 0; i < directions.size(); ++i) {
    const double s = std::max(beam_stddev_mps[i], 1e-6);
    const double w = 1.0 / (s * s);
    normal += w * directions[i] * directions[i].transpose();
    rhs += w * beam_velocity_mps[i] * directions[i];
  }
  // A well-posed Janus geometry has all eigenvalues of D^T D well above zero; three coplanar beams do not.
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(normal);
  if (eig.eigenvalues().minCoeff() <= 1e-9 * eig.eigenvalues().maxCoeff()) return std::nullopt;
  DvlSolution out;
  out.covariance = normal.inverse();
  out.velocity_mps = out.covariance * rhs;
  return out;
}

namespace {

struct DvlOptions {
  std::string topic = "/nav/dvl";
  int beam_count = 4;
  double beam_angle_rad = geo::deg_to_rad(30.0);
  double azimuth_offset_rad = geo::deg_to_rad(45.0);
  double min_range_m = 0.3;
  double max_range_m = 100.0;
  double velocity_noise_fraction = 0.002;             // k
  ErrorModelOptions velocity{.noise_stddev = 0.001};  // s0 and the per-beam bias, scale, outliers
  ErrorModelOptions range{.noise_stddev = 0.01};
  double beam_dropout_probability = 0.0;
  double dropout_probability = 0.0;
  bool water_track = false;
};

class Dvl final : public Sensor {
 public:
  Dvl(std::string name, geo::SensorMounting mounting, double rate_hz, Rng rng, DvlOptions o)
      : Sensor(std::move(name), std::move(mounting), rate_hz, rng), o_(std::move(o)) {
    directions_ = janus_beam_directions(o_.beam_count, o_.beam_angle_rad, o_.azimuth_offset_rad);
    for (int i = 0; i < o_.beam_count; ++i) {
      velocity_error_.emplace_back(o_.velocity);
      range_error_.emplace_back(o_.range);
    }
  }

  std::vector<std::string> topics() const override { return {o_.topic}; }

  void sample(const SensorContext& ctx) override {
    const VehicleTruth& truth = ctx.truth;
    const uint64_t ping = ++ping_number_;
    if (dropped(rng(), o_.dropout_probability)) return;

    const geo::Pose3 T_world_dvl = sensor_pose(truth);
    const Eigen::Vector3d& r_lever = mounting().lever_arm_body_m;
    // Velocity over ground of the DVL origin, world axes.
    const Eigen::Vector3d v_dvl_world =
        truth.T_world_body.rotate(truth.velocity_body_mps + truth.angular_velocity_body_radps.cross(r_lever));
    const Eigen::Quaterniond q_dvl_world = T_world_dvl.q.conjugate();

    const int n = o_.beam_count;
    std::vector<Ray> rays(n);
    std::vector<RayHit> hits(n);
    for (int i = 0; i < n; ++i) {
      rays[i].origin_m = T_world_dvl.p_m.cast<float>();
      rays[i].direction = (T_world_dvl.q * directions_[i]).normalized().cast<float>();
      rays[i].max_range_m = static_cast<float>(o_.max_range_m);
    }
    ctx.caster.cast(rays, hits);

    // Which beams see a target in range, and what it is.
    std::vector<bool> in_range(n, false);
    int bottom_beams = 0, hull_beams = 0;
    for (int i = 0; i < n; ++i) {
      const bool beam_lost = dropped(rng(), o_.beam_dropout_probability);
      const RayHit& h = hits[i];
      if (beam_lost || !h.hit() || h.kind == HitKind::kSurface) continue;
      if (h.range_m < o_.min_range_m || h.range_m > o_.max_range_m) continue;
      in_range[i] = true;
      (h.kind == HitKind::kStructure ? hull_beams : bottom_beams) += 1;
    }

    DvlVelocity m;
    m.set_stamp_ns(truth.stamp_ns);
    m.set_frame_id(name());
    m.set_sensor(name());
    m.set_sound_speed_mps(ctx.world.sound_speed_mps);
    m.set_ping_number(ping);

    const bool bottom_or_hull = bottom_beams + hull_beams >= 3;
    DvlVelocity::LockState lock = DvlVelocity::LOCK_NONE;
    if (bottom_or_hull) {
      lock = hull_beams > bottom_beams ? DvlVelocity::LOCK_HULL : DvlVelocity::LOCK_BOTTOM;
    } else if (o_.water_track) {
      lock = DvlVelocity::LOCK_WATER;
    }
    m.set_lock(lock);

    std::vector<Eigen::Vector3d> used_dirs;
    std::vector<double> used_v, used_sigma;
    double altitude_sum = 0.0;
    int altitude_beams = 0;
    for (int i = 0; i < n; ++i) {
      DvlBeam* beam = m.add_beams();
      beam->set_id(static_cast<uint32_t>(i + 1));
      set_vector(beam->mutable_direction(), directions_[i]);
      const bool valid = bottom_or_hull ? in_range[i] : lock == DvlVelocity::LOCK_WATER;
      beam->set_valid(valid);
      if (!valid) continue;
      // What the beam measures against: the water, a drifting object, or the fixed seabed / structure.
      Eigen::Vector3d v_target_world = Eigen::Vector3d::Zero();
      if (lock == DvlVelocity::LOCK_WATER) {
        v_target_world = truth.current_world_mps;
      } else if (hits[i].kind == HitKind::kObject) {
        for (const auto& obj : ctx.world.objects) {
          if (obj.id == hits[i].target) v_target_world = obj.velocity_mps;
        }
      }
      const Eigen::Vector3d v_rel_dvl = q_dvl_world * (v_dvl_world - v_target_world);
      const double sigma =
          std::hypot(o_.velocity.noise_stddev, o_.velocity_noise_fraction * v_rel_dvl.norm());
      const double speed_noise = o_.velocity_noise_fraction * v_rel_dvl.norm() * rng().normal();
      const double b =
          velocity_error_[i].apply(directions_[i].dot(v_rel_dvl), truth.t_s, rng()) + speed_noise;
      beam->set_velocity_mps(b);
      used_dirs.push_back(directions_[i]);
      used_v.push_back(b);
      used_sigma.push_back(sigma);
      if (lock != DvlVelocity::LOCK_WATER) {
        const double range = range_error_[i].apply(hits[i].range_m, truth.t_s, rng());
        beam->set_range_m(range);
        if (hits[i].kind != HitKind::kStructure) {
          altitude_sum += range * rays[i].direction.z();
          ++altitude_beams;
        }
      }
    }

    if (lock != DvlVelocity::LOCK_NONE) {
      if (auto sol = solve_beam_velocities(used_dirs, used_v, used_sigma)) {
        set_vector(m.mutable_velocity_mps(), sol->velocity_mps);
        set_covariance(m.mutable_velocity_covariance(), sol->covariance);
        m.set_velocity_valid(true);
        m.set_figure_of_merit_mps(std::sqrt(sol->covariance.diagonal().maxCoeff()));
      }
    }
    if (lock == DvlVelocity::LOCK_BOTTOM && altitude_beams > 0)
      m.set_altitude_m(altitude_sum / altitude_beams);
    ctx.out.write(o_.topic, truth.stamp_ns, m);
  }

 private:
  DvlOptions o_;
  std::vector<Eigen::Vector3d> directions_;
  std::vector<ScalarError> velocity_error_;
  std::vector<ScalarError> range_error_;
  uint64_t ping_number_ = 0;
};

}  // namespace

SensorType dvl_type() {
  return {"dvl", 5.0, "Doppler velocity log: Janus beams, bottom / hull / water track, velocity and altitude",
          [](Config& c, const std::string& name, const geo::SensorMounting& mounting, double rate_hz,
             const SensorBuildContext& build) -> std::unique_ptr<Sensor> {
            DvlOptions o;
            o.topic = read_topic(c, o.topic);
            o.beam_count = static_cast<int>(c.integer("beam_count", o.beam_count, {.min = 3, .max = 16}));
            o.beam_angle_rad = geo::deg_to_rad(
                c.number("beam_angle_deg", 30.0, {.min = 0.0, .max = 80.0, .min_exclusive = true}));
            o.azimuth_offset_rad = geo::deg_to_rad(c.number("beam_azimuth_offset_deg", 45.0));
            o.min_range_m = c.number("min_range_m", o.min_range_m, kNonNegative);
            o.max_range_m = c.number("max_range_m", o.max_range_m, kPositive);
            if (o.max_range_m <= o.min_range_m) c.fail("max_range_m", "must be > min_range_m");
            o.velocity_noise_fraction =
                c.number("velocity_noise_fraction", o.velocity_noise_fraction, kNonNegative);
            o.velocity = read_error_model(c, "velocity_", "_mps", 1.0, o.velocity);
            o.range = read_error_model(c, "range_", "_m", 1.0, o.range);
            o.beam_dropout_probability = c.number("beam_dropout_probability", 0.0, kProbability);
            o.dropout_probability = c.number("dropout_probability", 0.0, kProbability);
            o.water_track = c.boolean("water_track", false);
            c.finish();
            return std::make_unique<Dvl>(name, mounting, rate_hz, Rng::stream(build.seed, name),
                                         std::move(o));
          }};
}

}  // namespace auvkit::sim::nav
