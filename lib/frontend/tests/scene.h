// A synthetic planar scene for the front-end tests: line segments (weld lines, plate edges) and blobs
// (anodes, bolts, marine growth) as a hull or seabed shows them to an imaging sonar, seen from a pose
// through a sonar fan. Every view samples the structures afresh (as two sonar frames hit different
// points of the same edge), adds Gaussian position noise and uniform outliers inside the fan, so the
// truth of a registration is the relative pose of the two views by construction.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <random>
#include <vector>

#include "frontend/ndt.h"

namespace auvkit::frontend::testing {

struct Segment {
  Eigen::Vector2d a, b;
};
struct Blob {
  Eigen::Vector2d centre;
  double sigma_m;
};
struct Scene {
  std::vector<Segment> segments;
  std::vector<Blob> blobs;
};

// A fixed hand-made layout over x in [0, 24], y in [-12, 12] m: a grid of weld lines with gaps, a few
// diagonal edges and scattered blobs. Asymmetric so that no shifted copy fits it.
inline Scene hull_scene() {
  Scene s;
  s.segments = {{{2, -10}, {2, -3}},  {{2, 1}, {2, 9}},     {{7, -11}, {7, 4}},  {{12, -6}, {12, 11}},
                {{17, -10}, {17, 2}}, {{22, -4}, {22, 8}},  {{0, -5}, {9, -5}},  {{4, 3}, {20, 3}},
                {{10, -9}, {23, -9}}, {{3, 8}, {11, 10.5}}, {{14, -2}, {19, 6}}, {{5, -1}, {6.5, -2.5}}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(0, 24), uy(-12, 12), us(0.08, 0.25);
  for (int i = 0; i < 25; ++i) s.blobs.push_back({{ux(rng), uy(rng)}, us(rng)});
  return s;
}

// A different scene with the same statistics (for a wrong pair).
inline Scene other_scene(unsigned seed) {
  Scene s;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0, 24), uy(-12, 12), len(3, 12), ang(-3.14159, 3.14159),
      us(0.08, 0.25);
  for (int i = 0; i < 12; ++i) {
    const Eigen::Vector2d a(ux(rng), uy(rng));
    const double t = ang(rng), l = len(rng);
    s.segments.push_back({a, a + l * Eigen::Vector2d(std::cos(t), std::sin(t))});
  }
  for (int i = 0; i < 25; ++i) s.blobs.push_back({{ux(rng), uy(rng)}, us(rng)});
  return s;
}

struct Fan {
  double min_range_m = 1.0;
  double max_range_m = 12.0;
  double half_fov_rad = 0.785;  // 90 deg fan
};

struct ViewOptions {
  double points_per_m = 6;  // along segments
  int points_per_blob = 8;
  double noise_m = 0.03;  // per point, each axis
  double outlier_fraction = 0.1;
};

inline bool in_fan(const Eigen::Vector2d& p, const Fan& fan) {
  const double r = p.norm();
  return r >= fan.min_range_m && r <= fan.max_range_m &&
         std::abs(std::atan2(p.y(), p.x())) <= fan.half_fov_rad;
}

// Points of `scene` seen from the planar pose T_world_view, in the view's frame.
inline std::vector<Eigen::Vector2d> view(const Scene& scene, const Planar& T_world_view, std::mt19937& rng,
                                         const Fan& fan = {}, const ViewOptions& o = {}) {
  std::normal_distribution<double> noise(0, o.noise_m), unit(0, 1);
  std::uniform_real_distribution<double> u01(0, 1);
  const double c = std::cos(T_world_view.yaw_rad), s = std::sin(T_world_view.yaw_rad);
  auto to_view = [&](const Eigen::Vector2d& w) {
    const Eigen::Vector2d d(w.x() - T_world_view.x_m, w.y() - T_world_view.y_m);
    return Eigen::Vector2d(c * d.x() + s * d.y(), -s * d.x() + c * d.y());
  };
  std::vector<Eigen::Vector2d> out;
  auto keep = [&](const Eigen::Vector2d& w) {
    const Eigen::Vector2d v = to_view(w) + Eigen::Vector2d(noise(rng), noise(rng));
    if (in_fan(v, fan)) out.push_back(v);
  };
  for (const Segment& seg : scene.segments) {
    const int n = static_cast<int>(std::ceil((seg.b - seg.a).norm() * o.points_per_m));
    for (int i = 0; i < n; ++i) keep(seg.a + u01(rng) * (seg.b - seg.a));
  }
  for (const Blob& b : scene.blobs) {
    for (int i = 0; i < o.points_per_blob; ++i)
      keep(b.centre + b.sigma_m * Eigen::Vector2d(unit(rng), unit(rng)));
  }
  const int outliers = static_cast<int>(o.outlier_fraction * out.size());
  for (int i = 0; i < outliers; ++i) {
    const double r = fan.min_range_m + (fan.max_range_m - fan.min_range_m) * std::sqrt(u01(rng));
    const double a = (2 * u01(rng) - 1) * fan.half_fov_rad;
    out.emplace_back(r * std::cos(a), r * std::sin(a));
  }
  return out;
}

// T_a_b = T_world_a^-1 T_world_b for planar poses.
inline Planar relative(const Planar& a, const Planar& b) {
  const double c = std::cos(a.yaw_rad), s = std::sin(a.yaw_rad);
  const double dx = b.x_m - a.x_m, dy = b.y_m - a.y_m;
  return {c * dx + s * dy, -s * dx + c * dy, std::remainder(b.yaw_rad - a.yaw_rad, 2 * M_PI)};
}

}  // namespace auvkit::frontend::testing
