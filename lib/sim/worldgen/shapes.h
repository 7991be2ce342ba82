// Closed triangle meshes of the simulated objects and structures, built procedurally. Every mesh is
// watertight (eval::check_watertight passes: each edge shared by exactly two triangles with opposite
// winding) and its triangles are counter-clockwise seen from outside. A mesh may have several connected
// components (debris, a propeller's hub and blades), each of them closed.
//
// Frames: the object's own frame, x forward (a cylinder's axis, a ship's keel), y starboard, z down, centred
// on the object (sphere, cylinder, box: the centroid; wreck: the middle of its bounding box).
//
// Tessellation error: a sphere of radius r with `segments` meridians and segments / 2 rings is inscribed in
// the true sphere; a point of a face is at most r (1 - cos(pi / segments)^2) inside it (for 32 segments:
// 0.0096 r). A cylinder with n segments is at most r (1 - cos(pi / n)) inside its true surface (0.0048 r).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "eval/mesh.h"
#include "sim/random.h"

namespace auvkit::sim {

eval::TriangleMesh make_sphere_mesh(double radius_m, int segments = 32);
// Axis along x from -length/2 to +length/2, end caps closed.
eval::TriangleMesh make_cylinder_mesh(double radius_m, double length_m, int segments = 32);
// Extents size_m (x, y, z), centred.
eval::TriangleMesh make_box_mesh(const Eigen::Vector3d& size_m);
// A box with centre and rotation (R * (local corner) + centre): the building block of debris.
void append_box(eval::TriangleMesh& mesh, const Eigen::Vector3d& size_m, const Eigen::Vector3d& centre_m,
                const Eigen::Matrix3d& R = Eigen::Matrix3d::Identity());
void append_mesh(eval::TriangleMesh& mesh, const eval::TriangleMesh& part);

// A seeded cluster of 5..12 small boxes and plates inside a region of extent_m (x, y, z), resting on z = +z/2.
eval::TriangleMesh make_debris_mesh(const Eigen::Vector3d& extent_m, Rng& rng);

// A ship-like hull lofted from superellipse sections: length, beam and depth (keel to deck) in size_m, a
// blunt stern, a tapered bow and a deckhouse box aft. Closed; centred on its bounding box.
eval::TriangleMesh make_wreck_mesh(const Eigen::Vector3d& size_m);

// Translates a mesh so that the centre of its bounding box is at the origin; returns the shift applied.
Eigen::Vector3d centre_mesh(eval::TriangleMesh& mesh);
// Extents of the axis-aligned bounding box.
Eigen::Vector3d mesh_extent(const eval::TriangleMesh& mesh);

// A ship's stern with known geometry, in the stern frame: x forward, y starboard, z down, origin on the
// centreline at the waterline at the transom (the aft end of the hull section). The hull section runs from
// x = 0 to x = hull_length_m; the shaft leaves the transom aft (-x) at depth shaft_depth_m; the propeller
// (hub + blades) sits at the shaft's aft end, the rudder aft of it. Sizes are ship scale by default.
struct SternOptions {
  double hull_length_m = 30.0;
  double beam_m = 20.0;
  double draft_m = 8.0;              // waterline to keel at the forward end of the section
  double freeboard_m = 4.0;          // deck height above the waterline
  double propeller_diameter_m = 5.0;
  int blades = 4;
  double pitch_ratio = 0.8;          // pitch P / D: blade angle beta(r) = atan(P / (2 pi r))
  double blade_thickness_m = 0.12;
  double hub_diameter_m = 1.0;
  double hub_length_m = 1.2;
  double shaft_diameter_m = 0.6;
  double shaft_length_m = 3.0;       // transom to the forward face of the hub
  double rudder_height_m = 6.0;
  double rudder_chord_m = 3.5;
  double rudder_thickness_ratio = 0.15;  // NACA 00xx: maximum thickness / chord
  double rudder_gap_m = 0.8;         // hub aft face to the rudder's leading edge

  // Derived geometry, exposed so tests and truth know where the parts are.
  double shaft_depth_m() const;                 // depth of the shaft axis: draft - 0.55 D
  double propeller_x_m() const;                 // x of the propeller disc (mid-hub)
  double rudder_leading_edge_x_m() const;
};

struct NamedMesh {
  std::string part;  // "hull", "shaft", "propeller", "rudder"
  eval::TriangleMesh mesh;
};

// The four parts, each closed, in the stern frame.
std::vector<NamedMesh> make_stern_parts(const SternOptions& options);

}  // namespace auvkit::sim
