#include "vision/camera_model.h"

#include <cmath>
#include <sstream>

#include "core/error.h"

namespace auvkit::vision {

PinholeCamera PinholeCamera::from_calibration(int width, int height, std::span<const double> K,
                                              std::span<const double> D) {
  if (K.size() != 9) {
    throw core::UsageError("vision: camera calibration K has " + std::to_string(K.size()) +
                           " entries, must be 9 (3x3 row-major)");
  }
  if (K[1] != 0.0 || K[3] != 0.0 || K[6] != 0.0 || K[7] != 0.0 || K[8] != 1.0) {
    throw core::UsageError(
        "vision: camera calibration K is not a pinhole matrix (fx 0 cx; 0 fy cy; 0 0 1): skew or "
        "last row differs");
  }
  if (D.size() > 5) {
    throw core::UsageError("vision: camera calibration D has " + std::to_string(D.size()) +
                           " entries, plumb_bob takes at most 5 (k1 k2 p1 p2 k3)");
  }
  PinholeCamera c;
  c.width = width;
  c.height = height;
  c.fx = K[0];
  c.cx = K[2];
  c.fy = K[4];
  c.cy = K[5];
  double d[5] = {0, 0, 0, 0, 0};
  for (std::size_t i = 0; i < D.size(); ++i) d[i] = D[i];
  c.k1 = d[0];
  c.k2 = d[1];
  c.p1 = d[2];
  c.p2 = d[3];
  c.k3 = d[4];
  if (auto problem = c.check()) throw core::UsageError("vision: " + *problem);
  return c;
}

std::optional<std::string> PinholeCamera::check() const {
  std::ostringstream s;
  if (width <= 0 || height <= 0) {
    s << "camera size = " << width << "x" << height << ", must be positive";
    return s.str();
  }
  if (!(fx > 0.0) || !(fy > 0.0) || !std::isfinite(fx) || !std::isfinite(fy)) {
    s << "camera.fx, fy = " << fx << ", " << fy << ", must be finite and > 0";
    return s.str();
  }
  for (double v : {cx, cy, k1, k2, p1, p2, k3}) {
    if (!std::isfinite(v)) return std::string("camera principal point and distortion must be finite");
  }
  return std::nullopt;
}

Eigen::Vector2d PinholeCamera::distort(const Eigen::Vector2d& xy) const {
  const double x = xy.x(), y = xy.y();
  const double r2 = x * x + y * y;
  const double radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3));
  return {x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x),
          y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y};
}

Eigen::Vector2d PinholeCamera::undistort(const Eigen::Vector2d& xy_d) const {
  // Newton on distort(x) = x_d from x = x_d; the Jacobian by central differences is plenty for a
  // smooth 2-D map, and Newton converges where OpenCV's fixed-point iteration is slow (strong k1).
  Eigen::Vector2d x = xy_d;
  for (int it = 0; it < 50; ++it) {
    const Eigen::Vector2d f = distort(x) - xy_d;
    if (f.norm() < 1e-12) break;
    Eigen::Matrix2d J;
    const double h = 1e-7;
    for (int k = 0; k < 2; ++k) {
      Eigen::Vector2d dx = Eigen::Vector2d::Zero();
      dx[k] = h;
      J.col(k) = (distort(x + dx) - distort(x - dx)) / (2.0 * h);
    }
    x -= J.partialPivLu().solve(f);
  }
  return x;
}

std::optional<Eigen::Vector2d> PinholeCamera::project(const Eigen::Vector3d& p) const {
  if (!(p.z() > 0.0)) return std::nullopt;
  const Eigen::Vector2d d = distort(p.head<2>() / p.z());
  return Eigen::Vector2d(fx * d.x() + cx, fy * d.y() + cy);
}

Eigen::Vector2d PinholeCamera::pixel_to_normalized(const Eigen::Vector2d& px) const {
  return undistort(Eigen::Vector2d((px.x() - cx) / fx, (px.y() - cy) / fy));
}

Eigen::Vector3d PinholeCamera::unproject(const Eigen::Vector2d& px) const {
  return pixel_to_normalized(px).homogeneous().normalized();
}

bool PinholeCamera::contains(const Eigen::Vector2d& px, double margin) const {
  return px.x() >= -0.5 + margin && px.y() >= -0.5 + margin && px.x() <= width - 0.5 - margin &&
         px.y() <= height - 0.5 - margin;
}

}  // namespace auvkit::vision
