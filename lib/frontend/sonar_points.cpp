#include "frontend/sonar_points.h"

#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::frontend {

std::optional<std::string> PlaneProjectionOptions::check() const {
  if (!(max_abs_elevation_rad > 0 && max_abs_elevation_rad < std::numbers::pi / 2)) {
    std::ostringstream s;
    s << "sonar_points.max_abs_elevation_rad = " << max_abs_elevation_rad << ", must be in (0, pi/2)";
    return s.str();
  }
  return std::nullopt;
}

std::optional<Eigen::Vector2d> project_to_plane(double range_m, double bearing_rad, double roll_rad,
                                                double pitch_rad, const geo::SensorMounting& sonar,
                                                const LocalPlane& plane,
                                                const PlaneProjectionOptions& options) {
  if (const auto problem = options.check()) throw core::UsageError(*problem);
  if (!(range_m > 0) || !std::isfinite(range_m) || !std::isfinite(bearing_rad) || !std::isfinite(roll_rad) ||
      !std::isfinite(pitch_rad) || !std::isfinite(plane.plane_z_m)) {
    std::ostringstream s;
    s << "sonar_points: range " << range_m << " m, bearing " << bearing_rad << " rad, roll " << roll_rad
      << ", pitch " << pitch_rad << ", plane z " << plane.plane_z_m
      << " m: need a finite range > 0 and finite angles";
    throw core::UsageError(s.str());
  }
  // R_level_sonar and the sonar's origin in the level frame.
  const Eigen::Matrix3d R_level_body = geo::from_roll_pitch_yaw(roll_rad, pitch_rad, 0.0).toRotationMatrix();
  const Eigen::Matrix3d M = R_level_body * sonar.q_body_sensor.toRotationMatrix();
  const Eigen::Vector3d o = R_level_body * sonar.lever_arm_body_m;
  if (std::abs(plane.plane_z_m - o.z()) < 1e-6) {
    throw core::UsageError("sonar_points: the plane passes through the sonar (plane z " +
                           std::to_string(plane.plane_z_m) + " m): no elevation is defined");
  }
  // p_L.z(phi) = A cos phi + B sin phi + o.z
  const double cb = std::cos(bearing_rad), sb = std::sin(bearing_rad);
  const double A = range_m * (M(2, 0) * cb + M(2, 1) * sb);
  const double B = range_m * M(2, 2);
  const double amplitude = std::hypot(A, B);
  const double k = plane.plane_z_m - o.z();
  if (amplitude < std::abs(k)) return std::nullopt;  // the plane is beyond this range at every elevation
  const double psi = std::atan2(B, A), delta = std::acos(k / amplitude);
  std::optional<double> phi;
  for (const double candidate : {geo::wrap_pi(psi + delta), geo::wrap_pi(psi - delta)}) {
    if (std::abs(candidate) <= options.max_abs_elevation_rad &&
        (!phi || std::abs(candidate) < std::abs(*phi))) {
      phi = candidate;
    }
  }
  if (!phi) return std::nullopt;
  const Eigen::Vector3d p_sonar =
      range_m * Eigen::Vector3d(std::cos(*phi) * cb, std::cos(*phi) * sb, std::sin(*phi));
  const Eigen::Vector3d p_level = M * p_sonar + o;
  return Eigen::Vector2d(p_level.x(), p_level.y());
}

PlaneProjectionStats features_to_plane(std::span<const detect::FeaturePoint> features,
                                       const detect::PolarGeometry& geometry, double roll_rad,
                                       double pitch_rad, const geo::SensorMounting& sonar,
                                       const LocalPlane& plane, const PlaneProjectionOptions& options,
                                       std::vector<Eigen::Vector2d>& out) {
  out.clear();
  PlaneProjectionStats stats;
  for (const detect::FeaturePoint& f : features) {
    const auto p = project_to_plane(geometry.range_m(f.row), geometry.bearing_rad(f.col), roll_rad, pitch_rad,
                                    sonar, plane, options);
    if (p) {
      out.push_back(*p);
      ++stats.projected;
    } else {
      ++stats.off_plane;
    }
  }
  return stats;
}

}  // namespace auvkit::frontend
