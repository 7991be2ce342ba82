// Simulated still camera ("camera"): a pinhole camera with plumb_bob lens distortion that renders a mono8
// image by casting one ray per pixel through sim/raycast.h, lit by a lamp at the camera (docs/sim/camera.md).
//
// Camera frame: the OpenCV/ROS optical frame, x right in the image, y down, z along the optical axis. The
// scenario's mounting angles orient a forward-starboard-down frame whose x is the viewing direction; the
// sensor's frame (Sensor::mounting(), written to the file's metadata) is that frame times
// geo::q_fsd_optical(), so the default mounting looks straight ahead with image right = starboard.
//
// Pixel coordinates: OpenCV's, the centre of pixel (u, v) at (u, v); (0, 0) is the top-left pixel.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "sim/raycast.h"
#include "sim/sensor.h"

namespace auvkit::sim::optical {

// Intrinsics and the plumb_bob distortion as OpenCV and ROS define them: a point (X, Y, Z) in the camera
// frame has normalised coordinates x = X / Z, y = Y / Z, and with r^2 = x^2 + y^2
//   x_d = x (1 + k1 r^2 + k2 r^4 + k3 r^6) + 2 p1 x y + p2 (r^2 + 2 x^2)
//   y_d = y (1 + k1 r^2 + k2 r^4 + k3 r^6) + p1 (r^2 + 2 y^2) + 2 p2 x y
//   u = fx x_d + cx,  v = fy y_d + cy
struct PinholeModel {
  int width = 320;      // pixels
  int height = 240;     // pixels
  double fx = 277.128;  // focal length, pixels (default: a 60 deg horizontal field of view at 320 px)
  double fy = 277.128;  // pixels
  double cx = 159.5;    // principal point, pixels (default: the image centre, (width - 1) / 2)
  double cy = 119.5;    // pixels (default (height - 1) / 2)
  double k1 = -0.1, k2 = 0.02, p1 = 0.0, p2 = 0.0, k3 = 0.0;  // plumb_bob coefficients (dimensionless)

  // Normalised undistorted -> normalised distorted coordinates (the formula above).
  Eigen::Vector2d distort(const Eigen::Vector2d& xy) const;
  // The inverse of distort() by Newton's method from x_d; nullopt when it does not converge to 1e-12 or
  // lands where the lens folds (the Jacobian's determinant is not positive).
  std::optional<Eigen::Vector2d> undistort(const Eigen::Vector2d& xy_distorted) const;
  // The pixel where a camera-frame point appears; nullopt when it is not in front of the camera (Z <= 0)
  // or lies where the distortion polynomial folds. The pixel may be outside the image.
  std::optional<Eigen::Vector2d> project(const Eigen::Vector3d& p_camera_m) const;
  // The unit ray (camera frame) that images at pixel (u, v), distortion included; nullopt as undistort().
  std::optional<Eigen::Vector3d> pixel_ray(const Eigen::Vector2d& uv) const;

  // fx from a horizontal field of view across the image width: fx = (width / 2) / tan(fov / 2).
  static double focal_from_fov(int width, double horizontal_fov_rad);
};

// Everything the camera needs besides its name, mounting and rate. Intensities are fractions of the 8-bit
// full scale (1.0 = count 255).
struct CameraOptions {
  PinholeModel model;
  // Farthest hit rendered, m (default 10): beyond it a ray sees open water.
  double max_range_m = 10.0;
  // Water attenuation coefficient c, 1/m (default 0.1): the lamp's light travels 2 r, so exp(-2 c r).
  double attenuation_per_m = 0.1;
  // Lamp power times exposure, full scale at 1 m (default 3.0): albedo 0.5 head-on at 1.5 m is about 0.49.
  double gain = 3.0;
  // Backscatter haze at infinite range, full scale (default 0.03): haze(r) = backscatter (1 - exp(-2 c r)).
  double backscatter = 0.03;
  // Gaussian read noise stddev, full scale (default 0.004, about 1 count).
  double read_noise = 0.004;

  // "camera.width = 0, must be in [2, 4096]", or nullopt when valid. Also rejects a distortion that folds
  // inside the image (the radial polynomial must grow out to the farthest corner).
  std::optional<std::string> check() const;
};

// The view-independent reflectance (0..1) of a surface at world point p: hashed value noise over octaves
// of 2 to 30 cm plus sparse blobs from hashed cells (barnacles and paint chips on structures, pebbles on
// the seabed), weld seams on structures, sand ripples on the seabed. kNone and kSurface give 0.
double surface_albedo(const Eigen::Vector3d& p_world_m, HitKind kind);

// The value (full scale, before noise and quantisation) of a pixel whose ray hits a surface of `albedo`
// at range r with cos_incidence = cos(angle between the ray and the surface normal):
//   gain * albedo * cos / r^2 * exp(-2 c r) + backscatter (1 - exp(-2 c r))
// and, for a ray that hits nothing within max_range_m, backscatter (1 - exp(-2 c max_range_m)).
double shade(const CameraOptions& options, double albedo, double cos_incidence, double range_m);
double open_water(const CameraOptions& options);

// The camera sensor: topics /camera/<name>/raw (foxglove.RawImage, mono8) and /camera/<name>/calibration
// (foxglove.CameraCalibration, every frame). `mounting` is the sensor's optical frame in the body (see
// above: the registry's factory composes it from the scenario). Throws core::UsageError when options
// are invalid.
std::unique_ptr<Sensor> make_camera(const std::string& name, const geo::SensorMounting& mounting_optical,
                                    double rate_hz, Rng rng, const CameraOptions& options);

// The "camera" sensor type (default 1 Hz), for the registry in sim/sensors.cpp.
std::vector<SensorType> optical_sensor_types();

}  // namespace auvkit::sim::optical
