// Ray casting into the world: what every simulated sonar, the DVL, the altimeter and the coverage check
// see. The implementation (embree_caster.h) is a heavy module; sensor models use only this interface, so
// they build without Embree and test against any RayCaster (tests use a flat seabed).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <span>

namespace auvkit::sim {

// What a ray hit. The sea surface is the plane z = 0 (a ray going up from below hits it).
enum class HitKind : uint8_t { kNone, kSeabed, kSurface, kObject, kStructure };

struct Ray {
  Eigen::Vector3f origin_m = Eigen::Vector3f::Zero();  // world NED
  Eigen::Vector3f direction = Eigen::Vector3f::UnitX();  // unit
  float max_range_m = std::numeric_limits<float>::infinity();
};

struct RayHit {
  HitKind kind = HitKind::kNone;
  float range_m = std::numeric_limits<float>::infinity();  // along the ray; infinity when kind == kNone
  Eigen::Vector3f normal = Eigen::Vector3f::Zero();         // unit, facing the ray (dot(normal, dir) <= 0)
  float reflectivity = 0.0f;  // linear backscatter at normal incidence of what was hit (0..1)
  // kObject: WorldObject::id; kStructure: index into World::structures; otherwise 0.
  uint64_t target = 0;

  bool hit() const { return kind != HitKind::kNone; }
};

class RayCaster {
 public:
  virtual ~RayCaster() = default;
  // Moves the drifting objects to where they are at time t_s (seconds since mission start). Not
  // thread-safe; call it between batches of cast().
  virtual void set_time(double t_s) = 0;
  // The first hit of each ray (hits.size() == rays.size()). Thread-safe: sensors may cast in parallel.
  virtual void cast(std::span<const Ray> rays, std::span<RayHit> hits) const = 0;
};

}  // namespace auvkit::sim
