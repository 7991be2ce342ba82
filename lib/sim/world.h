// The simulated world: a seabed height field with its backscatter, objects (some drifting with the
// current), and structures (a ship hull, a stern) as triangle meshes. Everything in world NED metres
// (x north, y east, z down, origin at the mission origin on the sea surface).
//
// The world is plain data; worldgen.h builds one from a scenario, raycast.h shoots rays into it.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <string>
#include <vector>

#include "eval/mesh.h"

namespace auvkit::sim {

using eval::TriangleMesh;

// A regular grid of seabed depths (positive down) and backscatter, laid out like a foxglove.Grid on
// /truth/seabed: cell (row, col) at index row * columns + col, columns along north (x), rows along east
// (y), node (row, col) at (origin_north_m + col * cell_m, origin_east_m + row * cell_m). Depths are at the
// nodes and bilinear between them; outside the grid the edge value continues.
struct Seabed {
  double origin_north_m = 0.0;
  double origin_east_m = 0.0;
  double cell_m = 1.0;
  std::size_t rows = 0;
  std::size_t columns = 0;
  std::vector<float> depth_m;      // rows * columns
  std::vector<float> backscatter;  // rows * columns: linear reflectivity at normal incidence, 0..1

  std::size_t index(std::size_t row, std::size_t col) const { return row * columns + col; }
  double depth_at(double north_m, double east_m) const;
  double backscatter_at(double north_m, double east_m) const;
  double min_depth_m() const;
  double max_depth_m() const;
};

enum class ObjectShape { kSphere, kCylinder, kBox, kDebris, kWreck, kMesh };
// "sphere", "cylinder", ... (the scenario's names and TruthObject.shape).
std::string to_string(ObjectShape shape);

// An object on or above the seabed. Its mesh is in the object's own frame (centre at the origin; a
// cylinder's axis along x); the world pose at time t is (position_m + velocity_mps * t, orientation).
struct WorldObject {
  uint64_t id = 0;
  std::string class_name;  // "mine_like", "rock", "debris", "wreck", ... (per-class detection metrics)
  ObjectShape shape = ObjectShape::kSphere;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // at t = 0
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Eigen::Vector3d velocity_mps = Eigen::Vector3d::Zero();  // drift (the current's, for a drifting object)
  Eigen::Vector3d size_m = Eigen::Vector3d::Ones();        // extents along the object's axes
  float reflectivity = 0.5f;                               // linear, like Seabed::backscatter
  TriangleMesh mesh;                                       // object frame

  bool moving() const { return velocity_mps.squaredNorm() > 0.0; }
  Eigen::Vector3d position_at(double t_s) const { return position_m + velocity_mps * t_s; }
  // Radius of the circumscribing circle of the mesh in the horizontal plane (TruthObject.radius_m).
  double horizontal_radius_m() const;
};

// A fixed structure (hull, stern, pier) in world coordinates.
struct Structure {
  std::string name;
  TriangleMesh mesh;  // world NED
  float reflectivity = 0.8f;
};

struct World {
  Seabed seabed;
  std::vector<WorldObject> objects;
  std::vector<Structure> structures;
  Eigen::Vector3d current_mps = Eigen::Vector3d::Zero();  // ocean current in world NED, uniform
  double sound_speed_mps = 1500.0;
  // Where world (0, 0, 0) is on the Earth.
  double origin_latitude_deg = 0.0;
  double origin_longitude_deg = 0.0;
};

}  // namespace auvkit::sim
