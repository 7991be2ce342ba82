// The simulated camera against analytic planes: the lens model round trip, view-independent appearance,
// the lamp and water model, open water, the messages, the mounting and the scenario keys.
#include "sim/optical/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "foxglove/CameraCalibration.pb.h"
#include "foxglove/RawImage.pb.h"
#include "geo/mounting.h"
#include "geo/rotation.h"
#include "sim/config.h"

namespace auvkit::sim::optical {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct Plane {
  Eigen::Vector3d point_m;
  Eigen::Vector3d normal;  // unit
  HitKind kind = HitKind::kStructure;
};

// Infinite planes, nearest hit first, normal turned to face the ray.
class PlaneCaster : public RayCaster {
 public:
  std::vector<Plane> planes;
  void set_time(double) override {}
  void cast(std::span<const Ray> rays, std::span<RayHit> hits) const override {
    for (std::size_t i = 0; i < rays.size(); ++i) {
      const Eigen::Vector3d o = rays[i].origin_m.cast<double>(), d = rays[i].direction.cast<double>();
      RayHit best;
      for (const Plane& p : planes) {
        const double dn = d.dot(p.normal);
        if (std::abs(dn) < 1e-12) continue;
        const double t = (p.point_m - o).dot(p.normal) / dn;
        if (t <= 0.0 || t > rays[i].max_range_m || t >= best.range_m) continue;
        best.kind = p.kind;
        best.range_m = static_cast<float>(t);
        best.normal = (dn < 0 ? p.normal : Eigen::Vector3d(-p.normal)).cast<float>();
        best.reflectivity = 0.5f;
      }
      hits[i] = best;
    }
  }
};

struct Capture : msg::MessageSink {
  std::vector<std::pair<std::string, std::string>> messages;  // topic, bytes
  std::vector<std::string> types;
  void write(std::string_view topic, uint64_t, const google::protobuf::Message& m) override {
    messages.emplace_back(std::string(topic), m.SerializeAsString());
    types.push_back(m.GetDescriptor()->full_name());
  }
};

const SensorType& camera_type() {
  static const std::vector<SensorType> types = optical_sensor_types();
  return types.at(0);
}

// A camera built through the registry from scenario keys; `q_body_view` is the scenario mounting.
std::unique_ptr<Sensor> make(const nlohmann::json& keys,
                             const Eigen::Quaterniond& q_body_view = {1, 0, 0, 0}) {
  Config c(keys, "test.json", "sensors[0]");
  geo::SensorMounting m;
  m.q_body_sensor = q_body_view;
  World world;
  return camera_type().make(c, "cam", m, 1.0, SensorBuildContext{1, &world});
}

// Small, noiseless, haze-free images, with a distortion strong enough to matter (3 px at the corners).
nlohmann::json small_keys() {
  return {{"width", 41}, {"height", 31},  {"horizontal_fov_deg", 60.0}, {"k1", -0.12},        {"k2", 0.03},
          {"p1", 0.001}, {"p2", -0.0007}, {"read_noise", 0.0},          {"backscatter", 0.0}, {"gain", 1.0}};
}

// The vehicle pose that puts the camera's optical frame at T_world_camera.
VehicleTruth truth_for_camera(const Sensor& s, const geo::Pose3& T_world_camera) {
  VehicleTruth t;
  t.stamp_ns = 1'780'000'000'123'456'789ull;
  t.T_world_body = T_world_camera * s.mounting().T_body_sensor().inverse();
  return t;
}

foxglove::RawImage render(Sensor& s, const RayCaster& caster, const VehicleTruth& truth,
                          Capture* keep = nullptr) {
  World world;
  Capture local;
  Capture& sink = keep ? *keep : local;
  sink.messages.clear();
  sink.types.clear();
  s.sample({truth, world, caster, sink});
  EXPECT_EQ(sink.messages.size(), 2u);
  foxglove::RawImage image;
  EXPECT_TRUE(image.ParseFromString(sink.messages.at(0).second));
  return image;
}

int pixel(const foxglove::RawImage& im, int u, int v) {
  return static_cast<unsigned char>(im.data()[static_cast<std::size_t>(v) * im.step() + u]);
}

PinholeModel small_model() {
  PinholeModel m;
  m.width = 41;
  m.height = 31;
  m.fx = m.fy = PinholeModel::focal_from_fov(41, 60 * kDeg);
  m.cx = 20;
  m.cy = 15;
  m.k1 = -0.12, m.k2 = 0.03, m.p1 = 0.001, m.p2 = -0.0007, m.k3 = 0.0;
  return m;
}

TEST(CameraModel, PixelRaysRoundTripThroughProjectionWithDistortion) {
  const PinholeModel m = small_model();
  double worst_px = 0.0, most_distorted_px = 0.0;
  for (double v = 0; v <= 30; v += 2.5) {
    for (double u = 0; u <= 40; u += 2.5) {
      const auto ray = m.pixel_ray({u, v});
      ASSERT_TRUE(ray) << u << " " << v;
      EXPECT_NEAR(ray->norm(), 1.0, 1e-12);
      // Any point along the ray, at any depth, images back at the same pixel.
      for (double depth : {0.3, 1.5, 7.0}) {
        const auto uv = m.project(*ray * depth);
        ASSERT_TRUE(uv);
        worst_px = std::max(worst_px, (*uv - Eigen::Vector2d(u, v)).norm());
      }
      // How far the lens moves this pixel from where an ideal pinhole would put the ray.
      const Eigen::Vector2d ideal(m.fx * ray->x() / ray->z() + m.cx, m.fy * ray->y() / ray->z() + m.cy);
      most_distorted_px = std::max(most_distorted_px, (ideal - Eigen::Vector2d(u, v)).norm());
    }
  }
  EXPECT_LT(worst_px, 1e-8);
  EXPECT_GT(most_distorted_px, 1.0);  // the round trip is not trivially the identity
}

TEST(CameraModel, DistortionIsThePlumbBobFormula) {
  const PinholeModel m = small_model();
  // Hand evaluation of OpenCV's formula at (0.3, -0.2): r^2 = 0.13,
  // radial = 1 - 0.12 * 0.13 + 0.03 * 0.0169 = 0.984907,
  // x_d = 0.3 radial + 2 p1 (0.3)(-0.2) + p2 (0.13 + 0.18) = 0.2954721 - 0.00012 - 0.000217 = 0.2951351
  // y_d = -0.2 radial + p1 (0.13 + 0.08) + 2 p2 (0.3)(-0.2) = -0.1969814 + 0.00021 + 0.000084 = -0.1966874
  const Eigen::Vector2d d = m.distort({0.3, -0.2});
  EXPECT_NEAR(d.x(), 0.2951351, 1e-7);
  EXPECT_NEAR(d.y(), -0.1966874, 1e-7);
  const auto back = m.undistort(d);
  ASSERT_TRUE(back);
  EXPECT_NEAR(back->x(), 0.3, 1e-12);
  EXPECT_NEAR(back->y(), -0.2, 1e-12);
}

// Where the tests put the vehicle: off the structure's seams at y = 0 and z = 0.
const Eigen::Vector3d kStart(0.0, 0.41, 2.37);

// A hull-like plane facing south at x = north_m (the vehicle heads north: a forward camera faces it).
PlaneCaster wall_at(double north_m) {
  PlaneCaster c;
  c.planes.push_back({{north_m, 0, 0}, {-1, 0, 0}, HitKind::kStructure});
  return c;
}

// The vehicle heading north, level, `north_m` north of kStart.
VehicleTruth truth_at(double north_m) {
  VehicleTruth t;
  t.T_world_body.p_m = kStart + Eigen::Vector3d(north_m, 0, 0);
  return t;
}

TEST(Camera, TheSameSurfacePointHasTheSameAlbedoFromDifferentPoses) {
  nlohmann::json keys = small_keys();
  keys["gain"] = 3.0;  // bright (albedo 1 head-on at 1.7 m is 0.74 of full scale): finer quantisation
  auto camera = make(keys);
  const PinholeModel m = small_model();
  CameraOptions o;
  o.model = m;
  o.read_noise = 0.0;
  o.backscatter = 0.0;
  o.gain = 3.0;
  // A plane tilted 20 degrees from facing the camera, so that the views differ in incidence as well.
  PlaneCaster caster;
  const Eigen::Vector3d n = Eigen::Vector3d(-std::cos(20 * kDeg), std::sin(20 * kDeg), 0).normalized();
  caster.planes.push_back({kStart + Eigen::Vector3d(1.6, 0, 0), n, HitKind::kStructure});
  const geo::Pose3 T_world_a{geo::q_fsd_optical(), kStart};
  const foxglove::RawImage a = render(*camera, caster, truth_for_camera(*camera, T_world_a));

  // Pairs (pixel in A, pixel in B, direction B looks at the point from, relative to the plane normal).
  struct Pair {
    int ua, va, ub, vb;
    double azimuth_deg, elevation_deg;
  };
  const Pair pairs[] = {{20, 15, 5, 5, 30, 0},
                        {7, 22, 33, 9, -25, 15},
                        {35, 4, 20, 15, 10, -30},
                        {12, 12, 38, 28, -40, -10},
                        {28, 27, 2, 2, 0, 35}};
  double lowest = 1, highest = 0;
  for (const Pair& p : pairs) {
    // The surface point A's pixel sees (exact ray-plane intersection in the test).
    const Eigen::Vector3d ray_a = T_world_a.q * *m.pixel_ray({double(p.ua), double(p.va)});
    const double range_a = (caster.planes[0].point_m - T_world_a.p_m).dot(n) / ray_a.dot(n);
    const Eigen::Vector3d point = T_world_a.p_m + range_a * ray_a;
    // Camera B sits off that point's normal by the given angles at 1.7 m and turns so that its pixel
    // (ub, vb) looks straight at the point.
    const Eigen::Vector3d out = -n;  // towards the cameras
    const Eigen::Vector3d side = out.cross(Eigen::Vector3d::UnitZ()).normalized();
    const Eigen::Vector3d view = (Eigen::AngleAxisd(p.elevation_deg * kDeg, side) *
                                  Eigen::AngleAxisd(p.azimuth_deg * kDeg, Eigen::Vector3d::UnitZ()) * out)
                                     .normalized();
    const double range_b = 1.7;
    const Eigen::Vector3d ray_b_camera = *m.pixel_ray({double(p.ub), double(p.vb)});
    // R_world_b = R_world_a R_a_b with R_a_b turning B's pixel ray onto the direction to the point.
    const Eigen::Quaterniond q_a_b =
        Eigen::Quaterniond::FromTwoVectors(ray_b_camera, T_world_a.q.conjugate() * -view);
    const geo::Pose3 T_world_b{(T_world_a.q * q_a_b).normalized(), point + range_b * view};
    ASSERT_NEAR((T_world_b.q * ray_b_camera - (-view)).norm(), 0.0, 1e-9);
    const foxglove::RawImage b = render(*camera, caster, truth_for_camera(*camera, T_world_b));

    // Undo the shading (shade() without haze): albedo = I r^2 / (cos exp(-2 c r)).
    const double cos_a = std::abs(ray_a.dot(n)), cos_b = std::abs(view.dot(n));
    const double unit_a = shade(o, 1.0, cos_a, range_a), unit_b = shade(o, 1.0, cos_b, range_b);
    const double albedo_a = pixel(a, p.ua, p.va) / 255.0 / unit_a;
    const double albedo_b = pixel(b, p.ub, p.vb) / 255.0 / unit_b;
    // Quantisation: half a count in each image.
    const double tolerance = 0.5 / 255.0 / unit_a + 0.5 / 255.0 / unit_b + 1e-9;
    EXPECT_NEAR(albedo_a, albedo_b, tolerance) << "pixel (" << p.ua << ", " << p.va << ")";
    EXPECT_NEAR(albedo_a, surface_albedo(point, HitKind::kStructure), 0.5 / 255.0 / unit_a + 1e-9);
    lowest = std::min(lowest, albedo_a);
    highest = std::max(highest, albedo_a);
  }
  EXPECT_GT(highest - lowest, 0.1);  // the points differ: agreement is not a uniform wall
}

TEST(Camera, ImageDarkensWithRangeAsTheLampAndWaterModelSays) {
  nlohmann::json keys = small_keys();
  keys["attenuation_per_m"] = 0.25;
  keys["gain"] = 0.6;
  auto camera = make(keys);
  // The centre pixel (20, 15) lies on the optical axis (cx, cy = (w-1)/2, (h-1)/2): with the default
  // mounting it looks straight ahead (north) and sees the wall's point (4, 0.41, 2.37) head-on whatever
  // the range, so only the lamp and the water change: 255 * 0.6 * albedo / d^2 * exp(-2 * 0.25 * d).
  const PlaneCaster caster = wall_at(4.0);
  const double albedo = surface_albedo({4.0, 0.41, 2.37}, HitKind::kStructure);
  int previous = 256;
  for (double d : {0.7, 1.0, 1.4, 2.0, 2.8}) {
    const foxglove::RawImage im = render(*camera, caster, truth_at(4.0 - d));
    const double expected = 255.0 * 0.6 * albedo / (d * d) * std::exp(-2.0 * 0.25 * d);
    EXPECT_NEAR(pixel(im, 20, 15), expected, 0.5 + 1e-9) << d << " m";
    EXPECT_LT(pixel(im, 20, 15), previous) << d << " m";
    previous = pixel(im, 20, 15);
  }
}

TEST(Camera, ATexturedWallGivesAFeatureRichImage) {
  auto camera = make({{"read_noise", 0.0}});  // default 320 x 240
  const PlaneCaster caster = wall_at(1.5);
  const foxglove::RawImage im = render(*camera, caster, truth_at(0));
  ASSERT_EQ(im.data().size(), 320u * 240u);
  // Intensity spread and local contrast: the std over the image, and the mean absolute difference of
  // horizontal neighbours (value noise at 2 cm spans ~4 px at 1.5 m, so neighbours differ by a few counts).
  double sum = 0, sum2 = 0, grad = 0;
  for (int v = 0; v < 240; ++v) {
    for (int u = 0; u < 320; ++u) {
      const double x = pixel(im, u, v);
      sum += x;
      sum2 += x * x;
      if (u > 0) grad += std::abs(x - pixel(im, u - 1, v));
    }
  }
  const double n = 320.0 * 240.0;
  const double mean = sum / n, stddev = std::sqrt(sum2 / n - mean * mean);
  EXPECT_GT(mean, 60.0);  // albedo ~0.5 at 1.5 m with the default gain: ~0.49 of full scale head-on
  EXPECT_LT(mean, 200.0);
  EXPECT_GT(stddev, 20.0);
  EXPECT_GT(grad / (239.0 * 240.0), 2.0);
}

TEST(Camera, APixelThatSeesNothingIsDarkWater) {
  nlohmann::json keys = small_keys();
  keys["backscatter"] = 0.05;
  keys["max_range_m"] = 6.0;
  auto camera = make(keys);
  PlaneCaster nothing;
  const foxglove::RawImage im = render(*camera, nothing, VehicleTruth{});
  // Open water: the haze of a ray to max_range_m, 255 * 0.05 * (1 - exp(-2 * 0.1 * 6)) = 8.9 counts.
  const double expected = 255.0 * 0.05 * (1.0 - std::exp(-1.2));
  for (int v = 0; v < 31; v += 5) {
    for (int u = 0; u < 41; u += 5) EXPECT_NEAR(pixel(im, u, v), expected, 0.5 + 1e-9);
  }
  // A wall beyond max_range_m is not seen either.
  const PlaneCaster far = wall_at(6.5);
  EXPECT_NEAR(pixel(render(*camera, far, truth_at(0)), 20, 15), expected, 0.5 + 1e-9);
}

TEST(Camera, ReadNoiseHasTheConfiguredSpreadAndComesFromTheSensorsOwnStream) {
  nlohmann::json keys = small_keys();
  keys["read_noise"] = 0.02;  // 5.1 counts
  auto camera = make(keys);
  auto twin = make(keys);
  const PlaneCaster caster = wall_at(1.5);
  const foxglove::RawImage a = render(*camera, caster, truth_at(0));
  const foxglove::RawImage b = render(*camera, caster, truth_at(0));
  const foxglove::RawImage a_again = render(*twin, caster, truth_at(0));
  EXPECT_EQ(a.data(), a_again.data());  // same seed and name: the same noise
  // Two frames of the same scene differ only by noise: var(a - b) = 2 sigma^2.
  double sum2 = 0;
  int n = 0;
  for (int v = 0; v < 31; ++v) {
    for (int u = 0; u < 41; ++u) {
      const double d = pixel(a, u, v) - pixel(b, u, v);
      sum2 += d * d;
      ++n;
    }
  }
  const double sigma = std::sqrt(sum2 / n / 2.0);
  EXPECT_NEAR(sigma, 0.02 * 255.0, 0.15 * 0.02 * 255.0);
}

TEST(Camera, MessagesDecodeAsRawImageAndCameraCalibration) {
  auto camera = make(small_keys());
  EXPECT_EQ(camera->topics(), (std::vector<std::string>{"/camera/cam/raw", "/camera/cam/calibration"}));
  const PlaneCaster caster = wall_at(2.0);
  Capture sink;
  VehicleTruth t = truth_at(0);
  t.stamp_ns = 1'780'000'000'250'000'000ull;
  const foxglove::RawImage im = render(*camera, caster, t, &sink);
  ASSERT_EQ(sink.messages.size(), 2u);
  EXPECT_EQ(sink.messages[0].first, "/camera/cam/raw");
  EXPECT_EQ(sink.types[0], "foxglove.RawImage");
  EXPECT_EQ(im.width(), 41u);
  EXPECT_EQ(im.height(), 31u);
  EXPECT_EQ(im.step(), 41u);
  EXPECT_EQ(im.encoding(), "mono8");
  EXPECT_EQ(im.frame_id(), "cam");
  EXPECT_EQ(im.data().size(), 41u * 31u);
  EXPECT_EQ(im.timestamp().seconds(), 1'780'000'000);
  EXPECT_EQ(im.timestamp().nanos(), 250'000'000);

  EXPECT_EQ(sink.messages[1].first, "/camera/cam/calibration");
  EXPECT_EQ(sink.types[1], "foxglove.CameraCalibration");
  foxglove::CameraCalibration cal;
  ASSERT_TRUE(cal.ParseFromString(sink.messages[1].second));
  const PinholeModel m = small_model();
  EXPECT_EQ(cal.distortion_model(), "plumb_bob");
  EXPECT_EQ(cal.frame_id(), "cam");
  EXPECT_EQ(cal.width(), 41u);
  EXPECT_EQ(cal.height(), 31u);
  EXPECT_EQ(cal.timestamp().nanos(), 250'000'000);
  const std::vector<double> K(cal.k().begin(), cal.k().end()), D(cal.d().begin(), cal.d().end());
  const std::vector<double> R(cal.r().begin(), cal.r().end()), P(cal.p().begin(), cal.p().end());
  const std::vector<double> K_expected = {m.fx, 0, 20, 0, m.fy, 15, 0, 0, 1};
  ASSERT_EQ(K.size(), 9u);
  for (int i = 0; i < 9; ++i) EXPECT_NEAR(K[i], K_expected[i], 1e-9) << i;
  EXPECT_NEAR(m.fx, 20.5 / std::tan(30 * kDeg), 1e-9);  // from horizontal_fov_deg 60
  EXPECT_EQ(D, (std::vector<double>{-0.12, 0.03, 0.001, -0.0007, 0.0}));
  EXPECT_EQ(R, (std::vector<double>{1, 0, 0, 0, 1, 0, 0, 0, 1}));
  ASSERT_EQ(P.size(), 12u);
  EXPECT_NEAR(P[0], m.fx, 1e-9);
  EXPECT_NEAR(P[2], 20, 1e-9);
  EXPECT_NEAR(P[5], m.fy, 1e-9);
  EXPECT_NEAR(P[6], 15, 1e-9);
  EXPECT_EQ(P[10], 1.0);
  EXPECT_EQ(P[3], 0.0);
}

TEST(Camera, MountingIsTheOpticalFrameOfTheScenarioAngles) {
  // Scenario pitch -90 deg: looking down, image right = starboard, image top = forward (docs/frames.md).
  const Eigen::Quaterniond q_view = geo::from_roll_pitch_yaw(0, -90 * kDeg, 0);
  auto camera = make(small_keys(), q_view);
  const Eigen::Matrix3d R = camera->mounting().q_body_sensor.toRotationMatrix();
  EXPECT_NEAR((R.col(2) - Eigen::Vector3d(0, 0, 1)).norm(), 0, 1e-12);   // optical axis = body down
  EXPECT_NEAR((R.col(0) - Eigen::Vector3d(0, 1, 0)).norm(), 0, 1e-12);   // image right = starboard
  EXPECT_NEAR((R.col(1) - Eigen::Vector3d(-1, 0, 0)).norm(), 0, 1e-12);  // image down = aft
  // Over a seabed 3 m below the camera, the centre pixel sees it at 3 m, and the seabed's albedo is that
  // of the point straight below.
  PlaneCaster seabed;
  seabed.planes.push_back({{0, 0, 13}, {0, 0, -1}, HitKind::kSeabed});
  VehicleTruth t;
  t.T_world_body.p_m = {5, -2, 10};
  CameraOptions o;
  o.gain = 1.0;
  o.backscatter = 0.0;
  const foxglove::RawImage im = render(*camera, seabed, t);
  EXPECT_NEAR(pixel(im, 20, 15), 255.0 * shade(o, surface_albedo({5, -2, 13}, HitKind::kSeabed), 1.0, 3.0),
              0.5 + 1e-9);
}

TEST(Camera, ScenarioKeysAreValidatedWithTheirNames) {
  auto message = [](const nlohmann::json& keys) -> std::string {
    try {
      make(keys);
    } catch (const core::InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(message({{"width", 0}}).find("sensors[0].width"), std::string::npos);
  EXPECT_NE(message({{"focal", 300}}).find("focal"), std::string::npos);  // unknown key
  EXPECT_NE(message({{"fx", 300}, {"horizontal_fov_deg", 50}}).find("not both"), std::string::npos);
  // Barrel distortion this strong turns back before the corners of a 90-degree image.
  EXPECT_NE(message({{"horizontal_fov_deg", 90}, {"k1", -0.6}, {"k2", 0.0}}).find("fold"), std::string::npos)
      << message({{"horizontal_fov_deg", 90}, {"k1", -0.6}, {"k2", 0.0}});
  EXPECT_EQ(message(nlohmann::json::object()), "");
  EXPECT_EQ(CameraOptions{}.check(), std::nullopt);  // the defaults validate
  CameraOptions bad;
  bad.attenuation_per_m = -1;
  EXPECT_EQ(bad.check(), "camera.attenuation_per_m = -1, must be >= 0");
  EXPECT_EQ(camera_type().type, "camera");
  EXPECT_EQ(camera_type().default_rate_hz, 1.0);
}

}  // namespace
}  // namespace auvkit::sim::optical
