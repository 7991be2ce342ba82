#include "frontend/candidates.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "geo/rotation.h"

namespace auvkit::frontend {
namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Keeps the convex footprint counter-clockwise; throws naming the keyframe when it is degenerate or not
// convex.
Polygon checked_ccw(Polygon p, posegraph::Key id) {
  std::ostringstream what;
  what << "candidates: keyframe " << id << ": footprint ";
  if (p.size() < 3)
    throw core::UsageError(what.str() + "has " + std::to_string(p.size()) + " vertices (need >= 3)");
  for (const auto& v : p) {
    if (!v.allFinite()) throw core::UsageError(what.str() + "has a non-finite vertex");
  }
  const double area = signed_area(p);
  if (!(std::abs(area) > 1e-12)) throw core::UsageError(what.str() + "has zero area");
  if (area < 0) std::reverse(p.begin(), p.end());
  const double scale = std::abs(area);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto& a = p[i];
    const auto& b = p[(i + 1) % p.size()];
    const auto& c = p[(i + 2) % p.size()];
    if (cross(b - a, c - b) < -1e-9 * scale) throw core::UsageError(what.str() + "is not convex");
  }
  return p;
}

// Principal axes of a PSD covariance scaled by sqrt(n + kappa) = sqrt(3.5): the unscented transform's
// offsets with kappa = 0.5, where the centre and all six offsets weigh 1/7.
Eigen::Matrix3d sigma_offsets(const Eigen::Matrix3d& covariance, posegraph::Key id) {
  if (!covariance.allFinite() || (covariance - covariance.transpose()).cwiseAbs().maxCoeff() >
                                     1e-9 * std::max(1.0, covariance.cwiseAbs().maxCoeff())) {
    throw core::UsageError("candidates: keyframe " + std::to_string(id) +
                           ": covariance is not finite and symmetric");
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (covariance + covariance.transpose()));
  const Eigen::Vector3d lambda = es.eigenvalues();
  if (lambda.minCoeff() < -1e-9 * std::max(1.0, lambda.maxCoeff())) {
    throw core::UsageError("candidates: keyframe " + std::to_string(id) +
                           ": covariance is not positive semi-definite (eigenvalue " +
                           std::to_string(lambda.minCoeff()) + ")");
  }
  return es.eigenvectors() * (3.5 * lambda.cwiseMax(0.0)).cwiseSqrt().asDiagonal();
}

Planar relative_planar(const Planar& a, const Planar& b) {
  const double c = std::cos(a.yaw_rad), s = std::sin(a.yaw_rad);
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  return {c * dx + s * dy, -s * dx + c * dy, geo::wrap_pi(b.yaw_rad - a.yaw_rad)};
}

// Centre and radius of a circle around a polygon (vertex mean, farthest vertex), for a cheap pre-test.
std::pair<Eigen::Vector2d, double> bounding_circle(const Polygon& p) {
  Eigen::Vector2d c = Eigen::Vector2d::Zero();
  for (const auto& v : p) c += v;
  c /= static_cast<double>(p.size());
  double r = 0;
  for (const auto& v : p) r = std::max(r, (v - c).norm());
  return {c, r};
}

}  // namespace

double signed_area(const Polygon& polygon) {
  double twice = 0;
  for (std::size_t i = 0; i < polygon.size(); ++i)
    twice += cross(polygon[i], polygon[(i + 1) % polygon.size()]);
  return 0.5 * twice;
}

// Sutherland-Hodgman: clip the subject by each edge of the convex clip polygon in turn, keeping the part
// on the edge's left (inside, for counter-clockwise vertices).
Polygon clip_convex(const Polygon& subject, const Polygon& clip) {
  Polygon out = subject;
  for (std::size_t e = 0; e < clip.size() && !out.empty(); ++e) {
    const Eigen::Vector2d a = clip[e], b = clip[(e + 1) % clip.size()];
    auto side = [&](const Eigen::Vector2d& p) { return cross(b - a, p - a); };
    Polygon in = std::move(out);
    out.clear();
    for (std::size_t i = 0; i < in.size(); ++i) {
      const Eigen::Vector2d p = in[i], q = in[(i + 1) % in.size()];
      const double sp = side(p), sq = side(q);
      if (sp >= 0) out.push_back(p);
      if ((sp >= 0) != (sq >= 0)) out.push_back(p + (sp / (sp - sq)) * (q - p));
    }
  }
  return out.size() >= 3 ? out : Polygon{};
}

Polygon transform(const Polygon& polygon, const Planar& T) {
  const double c = std::cos(T.yaw_rad), s = std::sin(T.yaw_rad);
  Polygon out;
  out.reserve(polygon.size());
  for (const auto& v : polygon)
    out.emplace_back(c * v.x() - s * v.y() + T.x_m, s * v.x() + c * v.y() + T.y_m);
  return out;
}

double footprint_overlap(const Polygon& a, const Polygon& b) {
  const double smaller = std::min(std::abs(signed_area(a)), std::abs(signed_area(b)));
  if (!(smaller > 0)) return 0;
  const Polygon both = clip_convex(a, b);
  return both.empty() ? 0.0 : std::clamp(std::abs(signed_area(both)) / smaller, 0.0, 1.0);
}

Polygon sonar_fan_footprint(double min_range_m, double max_range_m, double fov_rad, int arc_segments,
                            double apex_x_m, double apex_y_m, double heading_rad) {
  if (!(min_range_m >= 0) || !(max_range_m > min_range_m) || !std::isfinite(max_range_m)) {
    std::ostringstream s;
    s << "candidates: sonar fan ranges " << min_range_m << " .. " << max_range_m << " m, need 0 <= min < max";
    throw core::UsageError(s.str());
  }
  if (!(fov_rad > 0 && fov_rad < std::numbers::pi)) {
    throw core::UsageError("candidates: sonar fan field of view " + std::to_string(fov_rad) +
                           " rad, need (0, pi)");
  }
  if (arc_segments < 1) throw core::UsageError("candidates: sonar fan arc_segments must be >= 1");
  const Eigen::Vector2d apex(apex_x_m, apex_y_m);
  auto at = [&](double r, double a) {
    return Eigen::Vector2d(apex + r * Eigen::Vector2d(std::cos(heading_rad + a), std::sin(heading_rad + a)));
  };
  const double half = 0.5 * fov_rad;
  Polygon p;
  // Counter-clockwise in (x, y): along the far arc with increasing angle, back along the near chord.
  for (int i = 0; i <= arc_segments; ++i) p.push_back(at(max_range_m, -half + fov_rad * i / arc_segments));
  if (min_range_m > 0) {
    p.push_back(at(min_range_m, half));
    p.push_back(at(min_range_m, -half));
  } else {
    p.push_back(apex);
  }
  return p;
}

Polygon camera_footprint(const geo::Pose3& T_level_camera, double fx_px, double fy_px, double cx_px,
                         double cy_px, int width_px, int height_px, double plane_z_m) {
  if (!(fx_px > 0) || !(fy_px > 0) || width_px < 1 || height_px < 1) {
    throw core::UsageError(
        "candidates: camera footprint needs fx, fy > 0 and an image of at least 1 x 1 pixels");
  }
  Polygon p;
  const Eigen::Vector3d o = T_level_camera.p_m;
  for (const auto& [u, v] :
       {std::pair<double, double>{0, 0}, {width_px, 0}, {width_px, height_px}, {0, height_px}}) {
    const Eigen::Vector3d d =
        T_level_camera.rotate(Eigen::Vector3d((u - cx_px) / fx_px, (v - cy_px) / fy_px, 1));
    const double t = (plane_z_m - o.z()) / d.z();
    if (!(t > 0) || !std::isfinite(t)) {
      std::ostringstream s;
      s << "candidates: camera footprint: the ray of image corner (" << u << ", " << v
        << ") does not reach the plane z = " << plane_z_m << " m ahead of the camera";
      throw core::UsageError(s.str());
    }
    const Eigen::Vector3d hit = o + t * d;
    p.emplace_back(hit.x(), hit.y());
  }
  if (signed_area(p) < 0) std::reverse(p.begin(), p.end());
  return p;
}

std::optional<std::string> CandidateOptions::check() const {
  std::ostringstream s;
  if (!(min_overlap > 0 && min_overlap <= 1)) {
    s << "candidates.min_overlap = " << min_overlap << ", must be in (0, 1]";
  } else if (!(min_probability >= 0 && min_probability <= 1)) {
    s << "candidates.min_probability = " << min_probability << ", must be in [0, 1]";
  } else if (min_index_gap < 1) {
    s << "candidates.min_index_gap = " << min_index_gap << ", must be >= 1";
  } else if (k < 1) {
    s << "candidates.k = " << k << ", must be >= 1";
  } else {
    return std::nullopt;
  }
  return s.str();
}

std::vector<Candidate> propose_links(std::span<const FootprintKeyframe> keyframes,
                                     const CandidateOptions& options) {
  if (const auto problem = options.check()) throw core::UsageError(*problem);
  const std::size_t n = keyframes.size();
  std::vector<Polygon> local(n), world(n);
  std::vector<Eigen::Matrix3d> covariance(n);
  std::vector<std::pair<Eigen::Vector2d, double>> circle(n);
  for (std::size_t i = 0; i < n; ++i) {
    const auto& kf = keyframes[i];
    if (!std::isfinite(kf.T_world_frame.x_m) || !std::isfinite(kf.T_world_frame.y_m) ||
        !std::isfinite(kf.T_world_frame.yaw_rad)) {
      throw core::UsageError("candidates: keyframe " + std::to_string(kf.id) + ": pose is not finite");
    }
    local[i] = checked_ccw(kf.footprint, kf.id);
    world[i] = transform(local[i], kf.T_world_frame);
    sigma_offsets(kf.covariance, kf.id);  // validates
    covariance[i] = kf.covariance;
    circle[i] = bounding_circle(world[i]);
  }
  std::vector<Candidate> out;
  for (std::size_t j = 0; j < n; ++j) {
    std::vector<Candidate> mine;
    for (std::size_t i = 0; i + static_cast<std::size_t>(options.min_index_gap) <= j; ++i) {
      const Eigen::Matrix3d offsets = sigma_offsets(covariance[i] + covariance[j], keyframes[j].id);
      // Pre-test: circles farther apart than their radii plus the largest sigma-point displacement
      // (translation, and the yaw swinging j's footprint about its origin) cannot overlap at any point.
      const double swing =
          offsets.row(2).cwiseAbs().maxCoeff() *
          (circle[j].second +
           (circle[j].first - Eigen::Vector2d(keyframes[j].T_world_frame.x_m, keyframes[j].T_world_frame.y_m))
               .norm());
      const double shift = offsets.topRows<2>().colwise().norm().maxCoeff();
      if ((circle[i].first - circle[j].first).norm() > circle[i].second + circle[j].second + shift + swing)
        continue;
      Candidate c;
      c.from = keyframes[i].id;
      c.to = keyframes[j].id;
      c.T_from_to = relative_planar(keyframes[i].T_world_frame, keyframes[j].T_world_frame);
      c.overlap = footprint_overlap(world[i], world[j]);
      int hits = c.overlap >= options.min_overlap ? 1 : 0;
      double sum = c.overlap;
      for (int axis = 0; axis < 3; ++axis) {
        for (const double sign : {1.0, -1.0}) {
          const Eigen::Vector3d d = sign * offsets.col(axis);
          const Planar& T = keyframes[j].T_world_frame;
          const double o = footprint_overlap(
              world[i], transform(local[j], {T.x_m + d.x(), T.y_m + d.y(), T.yaw_rad + d.z()}));
          sum += o;
          hits += o >= options.min_overlap ? 1 : 0;
        }
      }
      c.expected_overlap = sum / 7.0;
      c.probability = hits / 7.0;
      if (c.probability >= options.min_probability && c.probability > 0) mine.push_back(c);
    }
    std::sort(mine.begin(), mine.end(), [](const Candidate& a, const Candidate& b) {
      return a.probability != b.probability ? a.probability > b.probability
                                            : a.expected_overlap > b.expected_overlap;
    });
    if (mine.size() > static_cast<std::size_t>(options.k)) mine.resize(static_cast<std::size_t>(options.k));
    out.insert(out.end(), mine.begin(), mine.end());
  }
  return out;
}

}  // namespace auvkit::frontend
