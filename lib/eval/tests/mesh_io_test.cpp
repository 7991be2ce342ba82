// Mesh files: small PLY / OBJ / STL files written here with known content, the errors of damaged ones, and
// the real meshes of shared/data/meshes when present.
#include "eval/mesh_io.h"

#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <fstream>
#include <functional>

#include "core/error.h"
#include "eval/tests/test_meshes.h"
#include "testing/testing.h"

namespace auvkit::eval {
namespace {

void write_file(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// The message of the InputError that load_mesh(path) throws ("" when it does not throw).
std::string load_error(const std::string& path) {
  try {
    load_mesh(path);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

// Appends v as `size` bytes in the given byte order.
template <class T>
void put(std::string& out, T v, bool big_endian) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof v);
  if (big_endian != (std::endian::native == std::endian::big)) std::reverse(b, b + sizeof v);
  out.append(b, sizeof v);
}

// The unit cube's corners (index x + 2 y + 4 z) and its 6 faces as counter-clockwise quads from outside.
const int kCubeQuads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                              {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
Eigen::Vector3d cube_corner(int i) { return {double(i & 1), double((i >> 1) & 1), double((i >> 2) & 1)}; }

// A cube is what every loader below must give: 8 vertices, 12 triangles fanned from the quads, area 6,
// watertight, genus 0.
void expect_cube(const TriangleMesh& m) {
  ASSERT_EQ(m.vertices_m.size(), 8u);
  ASSERT_EQ(m.triangles.size(), 12u);
  EXPECT_NEAR(m.area_m2(), 6.0, 1e-12);
  const auto w = check_watertight(m);
  EXPECT_TRUE(w.watertight);
  EXPECT_EQ(w.genus, 0);
  EXPECT_NEAR(test_meshes::signed_volume(m), 1.0, 1e-12);
}

class MeshIo : public ::testing::Test {
 protected:
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  testing::TempDir dir_;
};

TEST_F(MeshIo, AsciiPlyWithExtraPropertiesAndElementsIsACube) {
  std::string s =
      "ply\r\nformat ascii 1.0\ncomment made by hand\nelement vertex 8\nproperty float x\nproperty uchar "
      "red\n"
      "property float y\nproperty float z\nproperty list uchar float extra\nelement edge 1\nproperty int a\n"
      "property int b\nelement face 6\nproperty uchar flags\nproperty list uchar int "
      "vertex_indices\nend_header\n";
  for (int i = 0; i < 8; ++i) {
    const auto p = cube_corner(i);
    s += std::to_string(p.x()) + " 255 " + std::to_string(p.y()) + " +" + std::to_string(p.z()) +
         " 2 0.5 1e3\n";
  }
  s += "0 1\n";
  for (const auto& q : kCubeQuads)
    s += "7 4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) + " " +
         std::to_string(q[3]) + "\n";
  write_file(path("cube.PLY"), s);
  const TriangleMesh m = load_mesh(path("cube.PLY"));
  expect_cube(m);
  // Fanned (v0, v1, v2), (v0, v2, v3).
  EXPECT_EQ(m.triangles[0], (std::array<uint32_t, 3>{0, 2, 3}));
  EXPECT_EQ(m.triangles[1], (std::array<uint32_t, 3>{0, 3, 1}));
}

// Binary PLY of the cube with double or float coordinates, any list types, an extra list to skip.
std::string binary_cube_ply(bool big_endian, bool doubles) {
  std::string s = std::string("ply\nformat ") + (big_endian ? "binary_big_endian" : "binary_little_endian") +
                  " 1.0\nelement vertex 8\n";
  const char* t = doubles ? "double" : "float32";
  s += std::string("property ") + t + " x\nproperty int16 quality\nproperty " + t + " y\nproperty " + t +
       " z\nelement face 6\nproperty list ushort uint8 texcoord\nproperty list uint int32 vertex_indices\n"
       "end_header\n";
  for (int i = 0; i < 8; ++i) {
    const auto p = cube_corner(i);
    auto coord = [&](double c) {
      doubles ? put<double>(s, c, big_endian) : put<float>(s, float(c), big_endian);
    };
    coord(p.x());
    put<int16_t>(s, -7, big_endian);
    coord(p.y());
    coord(p.z());
  }
  for (const auto& q : kCubeQuads) {
    put<uint16_t>(s, 2, big_endian);
    s += "\x01\x02";
    put<uint32_t>(s, 4, big_endian);
    for (int k : q) put<int32_t>(s, k, big_endian);
  }
  return s;
}

TEST_F(MeshIo, BinaryPlyInBothByteOrdersIsACube) {
  for (bool big : {false, true}) {
    for (bool doubles : {false, true}) {
      const std::string f =
          path(std::string("cube_") + (big ? "be" : "le") + (doubles ? "_d" : "_f") + ".ply");
      write_file(f, binary_cube_ply(big, doubles));
      SCOPED_TRACE(f);
      expect_cube(load_mesh(f));
    }
  }
}

TEST_F(MeshIo, SavePlyRoundTripsAndIsBinaryLittleEndian) {
  const TriangleMesh sphere = test_meshes::icosphere(2, 3.0);
  save_ply(sphere, path("sphere.ply"));
  std::ifstream in(path("sphere.ply"), std::ios::binary);
  std::string head(40, '\0');
  in.read(head.data(), 40);
  EXPECT_EQ(head.rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u) << head;
  const TriangleMesh back = load_mesh(path("sphere.ply"));
  ASSERT_EQ(back.vertices_m.size(), sphere.vertices_m.size());
  EXPECT_EQ(back.triangles, sphere.triangles);
  for (std::size_t i = 0; i < sphere.vertices_m.size(); ++i)  // stored as float
    EXPECT_LT((back.vertices_m[i] - sphere.vertices_m[i]).norm(), 1e-6);
}

TEST_F(MeshIo, ObjReadsSlashFormsNegativeIndicesAndFansPolygons) {
  std::string s = "# cube\nmtllib cube.mtl\no cube\n";
  for (int i = 0; i < 8; ++i) {
    const auto p = cube_corner(i);
    s += "v " + std::to_string(p.x()) + " " + std::to_string(p.y()) + "\t" + std::to_string(p.z()) + " 1.0\n";
  }
  s += "vt 0 0\nvn 0 0 1\ng sides\ns off\n";
  // Every index form: plain, v/vt, v//vn, v/vt/vn and negative (relative to the 8 vertices so far).
  s += "f 1 3 4 2\n";
  s += "f 5/1 6/1 8/1 7/1\r\n";
  s += "f 1//1 2//1 6//1 5//1\n";
  s += "f 3/1/1 7/1/1 8/1/1 4/1/1\n";
  s += "f -8 -4 -2 -6\n";  // 1 5 7 3
  s += "f 2 4 8\nf 2 8 6\n";
  write_file(path("cube.obj"), s);
  const TriangleMesh m = load_mesh(path("cube.obj"));
  expect_cube(m);
  EXPECT_EQ(m.triangles[8], (std::array<uint32_t, 3>{0, 4, 6}));
  EXPECT_EQ(m.triangles[9], (std::array<uint32_t, 3>{0, 6, 2}));
}

std::string ascii_stl_of(const TriangleMesh& m, const std::string& name) {
  std::string s = "solid " + name + "\n";
  for (const auto& t : m.triangles) {
    s += "  facet normal 0 0 0\n    outer loop\n";
    for (uint32_t k : t) {
      const auto& v = m.vertices_m[k];
      s += "      vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " +
           std::to_string(v.z()) + "\n";
    }
    s += "    endloop\n  endfacet\n";
  }
  return s + "endsolid " + name + "\n";
}

TEST_F(MeshIo, AsciiStlIsWeldedIntoAClosedCube) {
  write_file(path("cube.stl"), ascii_stl_of(test_meshes::unit_cube(), "a cube with spaces"));
  expect_cube(load_mesh(path("cube.stl")));
}

TEST_F(MeshIo, BinaryStlStartingWithSolidIsReadAsBinary) {
  const TriangleMesh cube = test_meshes::unit_cube();
  std::string s = "solid exported by a CAD tool that writes binary STL anyway";
  s.resize(80, ' ');
  put<uint32_t>(s, static_cast<uint32_t>(cube.triangles.size()), false);
  for (const auto& t : cube.triangles) {
    for (int k = 0; k < 3; ++k) put<float>(s, 0.0f, false);
    for (uint32_t k : t)
      for (int c = 0; c < 3; ++c) put<float>(s, float(cube.vertices_m[k][c]), false);
    s += std::string(2, '\0');
  }
  write_file(path("binary.stl"), s);
  expect_cube(load_mesh(path("binary.stl")));
  // Cut short: the error names the file and where it ends.
  write_file(path("short.stl"), "\x01" + s.substr(1, s.size() - 11));
  const std::string e = load_error(path("short.stl"));
  EXPECT_NE(e.find("short.stl"), std::string::npos) << e;
  EXPECT_NE(e.find("12 triangles"), std::string::npos) << e;
}

TEST_F(MeshIo, DamagedFilesNameTheFileAndThePlace) {
  // Binary PLY cut inside the faces.
  const std::string ply = binary_cube_ply(false, false);
  write_file(path("cut.ply"), ply.substr(0, ply.size() - 10));
  std::string e = load_error(path("cut.ply"));
  EXPECT_NE(e.find("cut.ply: at byte"), std::string::npos) << e;
  EXPECT_NE(e.find("face 5"), std::string::npos) << e;
  // ASCII PLY with a word where a number belongs, on line 8.
  write_file(path("word.ply"),
             "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\nproperty float z\n"
             "end_header\n1 2 three\n");
  e = load_error(path("word.ply"));
  EXPECT_NE(e.find("word.ply"), std::string::npos) << e;
  EXPECT_NE(e.find("line 8"), std::string::npos) << e;
  EXPECT_NE(e.find("three"), std::string::npos) << e;
  // PLY header problems.
  write_file(path("nohdr.ply"), "ply\nformat ascii 1.0\nelement vertex 1\n");
  EXPECT_NE(load_error(path("nohdr.ply")).find("end_header"), std::string::npos);
  write_file(path("notply.ply"), "solid x\n");
  EXPECT_NE(load_error(path("notply.ply")).find("not a PLY"), std::string::npos);
  // OBJ: a face using a vertex that does not exist, and an index 0.
  write_file(path("bad.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2 9\n");
  e = load_error(path("bad.obj"));
  EXPECT_NE(e.find("bad.obj"), std::string::npos) << e;
  EXPECT_NE(e.find("line 5"), std::string::npos) << e;
  write_file(path("zero.obj"), "v 0 0 0\nf 0 1 2\n");
  EXPECT_NE(load_error(path("zero.obj")).find("line 2"), std::string::npos);
  write_file(path("neg.obj"), "v 0 0 0\nf -1 -2 -3\n");
  EXPECT_NE(load_error(path("neg.obj")).find("line 2"), std::string::npos);
  // ASCII STL with a facet of two vertices.
  write_file(
      path("two.stl"),
      "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid\n");
  e = load_error(path("two.stl"));
  EXPECT_NE(e.find("line 6"), std::string::npos) << e;
  // Unknown extension and a missing file.
  EXPECT_NE(load_error(path("mesh.off")).find("extension"), std::string::npos);
  EXPECT_NE(load_error(path("absent.ply")).find("absent.ply"), std::string::npos);
}

TEST_F(MeshIo, EmptyAndTruncatedInputsThrow) {
  for (const char* name : {"empty.ply", "empty.obj", "empty.stl"}) {
    write_file(path(name), "");
    if (std::string(name) == "empty.obj") {
      EXPECT_TRUE(load_mesh(path(name)).triangles.empty());  // an OBJ without lines is an empty mesh
    } else {
      EXPECT_NE(load_error(path(name)), "") << name;
    }
  }
  // Every prefix of a binary PLY either loads the whole cube or throws InputError.
  const std::string ply = binary_cube_ply(true, true);
  for (std::size_t n = 0; n < ply.size(); n += 7) {
    write_file(path("prefix.ply"), ply.substr(0, n));
    EXPECT_NE(load_error(path("prefix.ply")), "") << n;
  }
}

TEST(MeshIoShared, SpotIsWatertightGenusZero) {
  AUVKIT_REQUIRE_SHARED(file, "meshes/spot.obj");
  const TriangleMesh m = load_mesh(file.string());
  EXPECT_EQ(m.triangles.size(), 5856u);
  EXPECT_EQ(m.vertices_m.size(), 2930u);
  const auto w = check_watertight(m);
  EXPECT_TRUE(w.watertight);
  EXPECT_EQ(w.genus, 0);
}

TEST(MeshIoShared, StanfordBunnyHasItsTriangles) {
  AUVKIT_REQUIRE_SHARED(file, "meshes/stanford_bunny.obj");
  const TriangleMesh m = load_mesh(file.string());
  EXPECT_EQ(m.triangles.size(), 69451u);
  const auto w = check_watertight(m);
  EXPECT_EQ(w.vertices, 34834u);
  EXPECT_EQ(w.boundary_edges, 223u);  // the holes in its base
  EXPECT_FALSE(w.watertight);
}

TEST(MeshIoShared, BigBenAsciiStlIsWelded) {
  AUVKIT_REQUIRE_SHARED(file, "meshes/sip_BigBen.stl");
  const TriangleMesh m = load_mesh(file.string());
  EXPECT_EQ(m.triangles.size(), 526u);
  EXPECT_EQ(m.vertices_m.size(), 270u);  // 3 x 526 corners welded
  EXPECT_EQ(check_watertight(m).boundary_edges, 12u);
}

}  // namespace
}  // namespace auvkit::eval
