#include "sim/embree/embree_caster.h"

#include <embree3/rtcore.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

namespace auvkit::sim {
namespace {

void check(RTCDevice device, const char* what) {
  const RTCError e = rtcGetDeviceError(device);
  if (e != RTC_ERROR_NONE) throw std::runtime_error(std::string("embree: ") + what + " failed (error " + std::to_string(e) + ")");
}

// A triangle geometry from a mesh (vertices converted to float), attached to scene; returns its id.
unsigned attach_mesh(RTCDevice device, RTCScene scene, const std::vector<Eigen::Vector3d>& vertices,
                     const std::vector<std::array<uint32_t, 3>>& triangles) {
  RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                        3 * sizeof(float), vertices.size()));
  auto* t = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                           3 * sizeof(uint32_t), triangles.size()));
  check(device, "allocating a mesh buffer");
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(vertices[i][k]);
  }
  for (std::size_t i = 0; i < triangles.size(); ++i) {
    for (int k = 0; k < 3; ++k) t[3 * i + k] = triangles[i][k];
  }
  rtcCommitGeometry(g);
  const unsigned id = rtcAttachGeometry(scene, g);
  rtcReleaseGeometry(g);
  return id;
}

struct StaticTarget {
  HitKind kind = HitKind::kNone;
  uint64_t target = 0;
  float reflectivity = 0.0f;
};

struct ObjectInstance {
  uint64_t id = 0;
  float reflectivity = 0.0f;
  Eigen::Matrix3f R_world_object;
  Eigen::Vector3d position_m;
  Eigen::Vector3d velocity_mps;
  RTCGeometry instance = nullptr;  // owned by the top scene
};

class EmbreeCaster final : public RayCaster {
 public:
  explicit EmbreeCaster(const World& world) : seabed_(world.seabed) {
    device_ = rtcNewDevice(nullptr);
    if (!device_) throw std::runtime_error("embree: cannot create a device");
    try {
      build(world);
    } catch (...) {
      release();
      throw;
    }
  }

  ~EmbreeCaster() override { release(); }
  EmbreeCaster(const EmbreeCaster&) = delete;
  EmbreeCaster& operator=(const EmbreeCaster&) = delete;

 private:
  void build(const World& world) {
    top_ = rtcNewScene(device_);
    rtcSetSceneFlags(top_, RTC_SCENE_FLAG_DYNAMIC);
    rtcSetSceneBuildQuality(top_, RTC_BUILD_QUALITY_LOW);
    static_ = rtcNewScene(device_);
    // Robust: a ray through a shared triangle edge of the seabed would otherwise slip through now and then.
    rtcSetSceneFlags(static_, RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(static_, RTC_BUILD_QUALITY_HIGH);

    if (seabed_.rows >= 2 && seabed_.columns >= 2 && seabed_.depth_m.size() == seabed_.rows * seabed_.columns) {
      add_seabed();
    }
    for (std::size_t i = 0; i < world.structures.size(); ++i) {
      const auto& s = world.structures[i];
      if (s.mesh.triangles.empty()) continue;
      const unsigned id = attach_mesh(device_, static_, s.mesh.vertices_m, s.mesh.triangles);
      target_for(id) = {HitKind::kStructure, i, s.reflectivity};
    }
    rtcCommitScene(static_);
    check(device_, "building the static scene");
    static_instance_ = add_instance(static_, Eigen::Matrix3f::Identity(), Eigen::Vector3f::Zero());

    for (const auto& o : world.objects) {
      if (o.mesh.triangles.empty()) continue;
      RTCScene scene = rtcNewScene(device_);
      object_scenes_.push_back(scene);
      rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
      attach_mesh(device_, scene, o.mesh.vertices_m, o.mesh.triangles);
      rtcCommitScene(scene);
      check(device_, "building an object scene");
      ObjectInstance inst{o.id, o.reflectivity, o.orientation.toRotationMatrix().cast<float>(), o.position_m,
                          o.velocity_mps, nullptr};
      const unsigned id = add_instance(scene, inst.R_world_object, o.position_m.cast<float>());
      inst.instance = rtcGetGeometry(top_, id);
      if (instance_object_.size() <= id) instance_object_.resize(id + 1, -1);
      instance_object_[id] = static_cast<int>(objects_.size());
      objects_.push_back(inst);
    }
    rtcCommitScene(top_);
    check(device_, "building the top-level scene");
  }

  void release() {
    if (top_) rtcReleaseScene(top_);
    if (static_) rtcReleaseScene(static_);
    for (RTCScene s : object_scenes_) rtcReleaseScene(s);
    rtcReleaseDevice(device_);
  }

 public:
  void set_time(double t_s) override {
    bool changed = false;
    for (auto& o : objects_) {
      if (o.velocity_mps.squaredNorm() == 0.0) continue;
      set_transform(o.instance, o.R_world_object, (o.position_m + o.velocity_mps * t_s).cast<float>());
      changed = true;
    }
    if (changed) {
      rtcCommitScene(top_);
      check(device_, "recommitting the top-level scene");
    }
  }

  void cast(std::span<const Ray> rays, std::span<RayHit> hits) const override {
    constexpr std::size_t kBatch = 64;
    std::array<RTCRayHit, kBatch> batch;
    std::array<float, kBatch> surface_t;
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    const std::size_t n = std::min(rays.size(), hits.size());
    for (std::size_t first = 0; first < n; first += kBatch) {
      const std::size_t count = std::min(kBatch, n - first);
      for (std::size_t k = 0; k < count; ++k) {
        const Ray& r = rays[first + k];
        // The surface z = 0 from below: t = -z / d_z; the ray is clipped there.
        float t_surface = std::numeric_limits<float>::infinity();
        if (r.origin_m.z() > 0.0f && r.direction.z() < 0.0f) t_surface = -r.origin_m.z() / r.direction.z();
        surface_t[k] = t_surface;
        RTCRayHit& h = batch[k];
        h.ray.org_x = r.origin_m.x();
        h.ray.org_y = r.origin_m.y();
        h.ray.org_z = r.origin_m.z();
        h.ray.dir_x = r.direction.x();
        h.ray.dir_y = r.direction.y();
        h.ray.dir_z = r.direction.z();
        h.ray.tnear = 0.0f;
        h.ray.tfar = std::min(r.max_range_m, t_surface);
        h.ray.time = 0.0f;
        h.ray.mask = ~0u;  // Debian's Embree is built with ray masks: a zero mask misses everything
        h.ray.id = static_cast<unsigned>(k);
        h.ray.flags = 0;
        h.hit.geomID = RTC_INVALID_GEOMETRY_ID;
        h.hit.primID = RTC_INVALID_GEOMETRY_ID;
        h.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
      }
      rtcIntersect1M(top_, &context, batch.data(), static_cast<unsigned>(count), sizeof(RTCRayHit));
      for (std::size_t k = 0; k < count; ++k) fill(rays[first + k], batch[k], surface_t[k], hits[first + k]);
    }
  }

 private:
  void add_seabed() {
    const auto& s = seabed_;
    std::vector<Eigen::Vector3d> vertices(s.rows * s.columns);
    for (std::size_t r = 0; r < s.rows; ++r) {
      for (std::size_t c = 0; c < s.columns; ++c) {
        vertices[s.index(r, c)] = Eigen::Vector3d(s.origin_north_m + c * s.cell_m, s.origin_east_m + r * s.cell_m,
                                                  s.depth_m[s.index(r, c)]);
      }
    }
    std::vector<std::array<uint32_t, 3>> triangles;
    triangles.reserve(2 * (s.rows - 1) * (s.columns - 1));
    for (std::size_t r = 0; r + 1 < s.rows; ++r) {
      for (std::size_t c = 0; c + 1 < s.columns; ++c) {
        const auto a = static_cast<uint32_t>(s.index(r, c)), b = static_cast<uint32_t>(s.index(r, c + 1));
        const auto d = static_cast<uint32_t>(s.index(r + 1, c)), e = static_cast<uint32_t>(s.index(r + 1, c + 1));
        triangles.push_back({a, b, e});
        triangles.push_back({a, e, d});
      }
    }
    const unsigned id = attach_mesh(device_, static_, vertices, triangles);
    target_for(id) = {HitKind::kSeabed, 0, 0.0f};
  }

  StaticTarget& target_for(unsigned geom_id) {
    if (static_targets_.size() <= geom_id) static_targets_.resize(geom_id + 1);
    return static_targets_[geom_id];
  }

  static void set_transform(RTCGeometry g, const Eigen::Matrix3f& R, const Eigen::Vector3f& p) {
    // RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR: the three columns of R, then the translation.
    float xfm[12];
    for (int c = 0; c < 3; ++c) {
      for (int r = 0; r < 3; ++r) xfm[3 * c + r] = R(r, c);
    }
    for (int r = 0; r < 3; ++r) xfm[9 + r] = p[r];
    rtcSetGeometryTransform(g, 0, RTC_FORMAT_FLOAT3X4_COLUMN_MAJOR, xfm);
    rtcCommitGeometry(g);
  }

  unsigned add_instance(RTCScene scene, const Eigen::Matrix3f& R, const Eigen::Vector3f& p) {
    RTCGeometry g = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(g, scene);
    set_transform(g, R, p);
    const unsigned id = rtcAttachGeometry(top_, g);
    rtcReleaseGeometry(g);
    check(device_, "adding an instance");
    return id;
  }

  void fill(const Ray& ray, const RTCRayHit& h, float t_surface, RayHit& out) const {
    out = RayHit{};
    if (h.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
      if (std::isfinite(t_surface) && t_surface <= ray.max_range_m) {
        out.kind = HitKind::kSurface;
        out.range_m = t_surface;
        out.normal = Eigen::Vector3f(0, 0, 1);
        out.reflectivity = kSurfaceReflectivity;
      }
      return;
    }
    // Embree reports the normal of an instanced triangle in the instance's (object) frame.
    Eigen::Vector3f n(h.hit.Ng_x, h.hit.Ng_y, h.hit.Ng_z);
    out.range_m = h.ray.tfar;
    const unsigned inst = h.hit.instID[0];
    if (inst == static_instance_) {
      const StaticTarget& t = static_targets_[h.hit.geomID];
      out.kind = t.kind;
      out.target = t.target;
      if (t.kind == HitKind::kSeabed) {
        const Eigen::Vector3f p = ray.origin_m + ray.direction * out.range_m;
        out.reflectivity = static_cast<float>(seabed_.backscatter_at(p.x(), p.y()));
      } else {
        out.reflectivity = t.reflectivity;
      }
    } else {
      const ObjectInstance& o = objects_[instance_object_[inst]];
      out.kind = HitKind::kObject;
      out.target = o.id;
      out.reflectivity = o.reflectivity;
      n = o.R_world_object * n;
    }
    const float len = n.norm();
    n = len > 0 ? Eigen::Vector3f(n / len) : Eigen::Vector3f(-ray.direction);
    if (n.dot(ray.direction) > 0) n = -n;
    out.normal = n;
  }

  Seabed seabed_;
  RTCDevice device_ = nullptr;
  RTCScene top_ = nullptr;
  RTCScene static_ = nullptr;
  unsigned static_instance_ = RTC_INVALID_GEOMETRY_ID;
  std::vector<RTCScene> object_scenes_;
  std::vector<StaticTarget> static_targets_;  // by geometry id in the static scene
  std::vector<ObjectInstance> objects_;
  std::vector<int> instance_object_;  // top-scene geometry id -> index into objects_
};

}  // namespace

std::unique_ptr<RayCaster> make_embree_caster(const World& world) { return std::make_unique<EmbreeCaster>(world); }

}  // namespace auvkit::sim
