// The RayCaster over Intel Embree 3 (the implementation is in the .cpp: no Embree type here).
//
// Scene layout:
//   static scene   the seabed as a triangle mesh (two triangles per grid cell, vertices at the nodes: a
//                  plane seabed is exact, elsewhere the surface is the cell's two-triangle interpolation,
//                  within the bilinear Seabed::depth_at at the nodes and along the cell edges) and every
//                  structure as a static triangle mesh, in world NED
//   object scenes  one per WorldObject, its mesh in the object's frame
//   top scene      one instance of the static scene (identity) and one instance per object with the
//                  transform T_world_object(t) = [R | position_m + velocity_mps t]
// set_time(t) rewrites the transforms of the moving objects and recommits only the top scene (instances,
// no triangles), so it costs O(objects), not O(triangles).
//
// The sea surface is the plane z = 0, analytic: a ray starting below it (z > 0) and going up (d_z < 0)
// reaches it at t = -z / d_z; it is clipped to that range, and a ray that hits nothing before the surface
// hits the surface (kind kSurface, normal (0, 0, 1), reflectivity kSurfaceReflectivity). Nothing outside
// the seabed grid exists: a ray that leaves the grid without hitting anything misses (kNone).
//
// Hits: range along the ray, the triangle's unit geometric normal turned to face the ray, reflectivity
// Seabed::backscatter_at(hit) for the seabed, WorldObject::reflectivity / Structure::reflectivity
// otherwise, target = object id or structure index.
//
// The caster copies what it needs from the world (the world may go away). cast() is thread-safe; each call
// traces its rays in batches of 64 through rtcIntersect1M.
#pragma once

#include <memory>

#include "sim/raycast.h"
#include "sim/world.h"

namespace auvkit::sim {

constexpr float kSurfaceReflectivity = 0.05f;

// Throws std::runtime_error("embree: ...") when Embree fails (device or build error).
std::unique_ptr<RayCaster> make_embree_caster(const World& world);

}  // namespace auvkit::sim
