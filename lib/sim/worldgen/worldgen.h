// Building the simulated world from a scenario's "world" object (docs/sim/world.md has every key): the
// seabed (base depth, plane gradient, ridges, trenches, sand ripples, rocks, fractal roughness, sediment
// backscatter, or a GeoTIFF depth grid), objects (spheres, cylinders, boxes, debris, wrecks, meshes; placed
// by hand or at random, resting on the seabed or not, fixed or drifting with the current) and structures
// (mesh files or a procedural ship stern).
//
// Determinism: the seabed draws only from Rng::stream(seed, "world/seabed"), random objects from
// "world/objects" and debris shapes from "world/debris/<id>", so the same scenario and seed give the same
// world byte for byte, and adding an object does not change the seabed.
//
// Seabed depth at a node (north n, east e), positive down:
//   d(n, e) = depth_m + g_n n + g_e e                                       plane
//           - sum_ridges  h exp(-dist^2 / (2 w^2))  + sum_trenches  h exp(-dist^2 / (2 w^2))
//           - (H / 2) sin(2 pi (k . p) / lambda)     over each ripple field (k unit, across the crests)
//           - sum_rocks  h_r exp(-|p - c_r|^2 / (2 (r_r / 2)^2))
//           + a sum_octaves 0.5^o V(p 2^o / L)        value noise V in [-1, 1], smoothstep-interpolated
// with dist the distance from p to the ridge's line (or segment when length_m is given).
//
// Errors: core::InputError naming the scenario file and the JSON path ("scenario.json: world.objects[2].shape:
// must be one of ...").
#pragma once

#include <cstdint>
#include <filesystem>

#include "sim/config.h"
#include "sim/world.h"
#include "sim/worldgen/shapes.h"

namespace auvkit::sim {

// The whole world; relative file paths resolve against scenario_dir. Calls world.finish() (and finish()
// on every nested object), so an unknown key is an error.
World build_world(Config& world, uint64_t seed, const std::filesystem::path& scenario_dir);

// The parts, for tests and other tools. build_objects needs the seabed to rest objects on it.
Seabed build_seabed(Config& seabed, uint64_t seed, const std::filesystem::path& scenario_dir);
std::vector<WorldObject> build_objects(Config& world, const Seabed& seabed, const Eigen::Vector3d& current_mps,
                                       uint64_t seed, const std::filesystem::path& scenario_dir);
std::vector<Structure> build_structures(Config& world, const std::filesystem::path& scenario_dir);

// Puts the object's lowest point on the seabed: the centre depth is the largest z at which no mesh vertex
// (rotated by the object's orientation, at the object's horizontal position) lies below the seabed under
// it, plus burial_m.
void rest_on_seabed(WorldObject& object, const Seabed& seabed, double burial_m = 0.0);

// The seabed's backscatter (linear reflectivity at normal incidence) of each sediment class.
struct SedimentReflectivity {
  double mud = 0.03;
  double sand = 0.10;
  double gravel = 0.20;
  double rock = 0.35;
};

}  // namespace auvkit::sim
