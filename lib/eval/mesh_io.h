// Triangle mesh files: PLY (ASCII and binary, little and big endian), OBJ (triangles and polygons, which
// are fanned), STL (ASCII and binary). Used by auv-eval, auv-sim (structures) and mesh-build.
#pragma once

#include <string>

#include "eval/mesh.h"

namespace auvkit::eval {

// By extension (.ply, .obj, .stl; case-insensitive). STL's unshared corners are welded exactly
// (weld_vertices(mesh, 0)), so watertightness can be checked. Throws core::InputError naming the file, the
// byte offset or line, and what was wrong.
TriangleMesh load_mesh(const std::string& path);

// Binary little-endian PLY (vertex x y z as float, face vertex_indices as uchar + uint). Atomic (tmp +
// rename); throws core::OutputError.
void save_ply(const TriangleMesh& mesh, const std::string& path);

}  // namespace auvkit::eval
