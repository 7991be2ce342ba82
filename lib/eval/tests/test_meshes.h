// Meshes with known geometry and topology for the eval tests.
#pragma once

#include "eval/mesh.h"

namespace auvkit::eval::test_meshes {

// [0, 1]^3: 8 vertices (index x + 2 y + 4 z), 12 triangles, counter-clockwise seen from outside.
TriangleMesh unit_cube();
// The regular icosahedron subdivided `subdivisions` times, vertices pushed onto the sphere of `radius`
// about the origin: 20 * 4^s triangles, outward.
TriangleMesh icosphere(int subdivisions, double radius);
// A torus of major radius R and minor radius r on an n_major x n_minor grid of quads: V = n m, E = 3 n m,
// F = 2 n m, chi = 0.
TriangleMesh torus(int n_major, int n_minor, double R, double r);
// The square [0, size]^2 at height z (NED z), nx x ny quads, two triangles each, normals +z.
TriangleMesh grid_plane(int nx, int ny, double size, double z = 0.0);
// Signed volume (1/6) sum a . (b x c): positive for a closed outward mesh.
double signed_volume(const TriangleMesh& mesh);

}  // namespace auvkit::eval::test_meshes
