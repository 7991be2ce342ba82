// Runs the mesh readers' fuzz entry point under ctest: over small meshes of every format and fixed-seed
// mutations of them (byte flips, truncations, insertions of digits and separators, deletions). The
// harness aborts on a broken promise, so the test fails by crashing.
#include <gtest/gtest.h>

#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "eval/mesh_io.h"
#include "eval/tests/test_meshes.h"
#include "testing/testing.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace auvkit::eval {
namespace {

enum Format : char { kPly = 0, kObj = 1, kStl = 2 };

void run(char format, const std::string& file) {
  std::string input(1, format);
  input += file;
  LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(input.data()), input.size());
}

// Characters the format is made of: what a damaged file is likely to hold (the NUL is meant).
constexpr std::string_view kInsertable{"\n\r \t/-+9.0e\0", sizeof "\n\r \t/-+9.0e\0" - 1};

std::string mutate(std::string v, std::mt19937& rng) {
  return testing::mutate_text(std::move(v), rng, kInsertable);
}

std::string read_file(const std::string& path) { return testing::read_text_file(path); }

std::vector<std::pair<char, std::string>> seeds() {
  std::vector<std::pair<char, std::string>> out;
  const TriangleMesh cube = test_meshes::unit_cube();
  testing::TempDir dir;
  save_ply(cube, (dir / "cube.ply").string());
  out.emplace_back(kPly, read_file((dir / "cube.ply").string()));
  std::string ascii_ply =
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\nproperty double z\n"
      "element face 12\nproperty list uchar int vertex_indices\nend_header\n";
  std::string obj, stl = "solid cube\n";
  for (const auto& v : cube.vertices_m) {
    ascii_ply += std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
    obj += "v " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) + "\n";
  }
  std::string binary_stl(80, ' ');
  const auto n = static_cast<uint32_t>(cube.triangles.size());
  binary_stl.append(reinterpret_cast<const char*>(&n), 4);
  for (const auto& t : cube.triangles) {
    ascii_ply += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) + "\n";
    obj += "f " + std::to_string(t[0] + 1) + "/1 " + std::to_string(t[1] + 1) + "//2 -" +
           std::to_string(8 - t[2]) + "\n";
    stl += "facet normal 0 0 0\nouter loop\n";
    binary_stl.append(12, '\0');
    for (uint32_t k : t) {
      const auto& v = cube.vertices_m[k];
      stl += "vertex " + std::to_string(v.x()) + " " + std::to_string(v.y()) + " " + std::to_string(v.z()) +
             "\n";
      for (int c = 0; c < 3; ++c) {
        const float f = static_cast<float>(v[c]);
        binary_stl.append(reinterpret_cast<const char*>(&f), 4);
      }
    }
    binary_stl.append(2, '\0');
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid cube\n";
  out.emplace_back(kPly, ascii_ply);
  out.emplace_back(kObj, obj);
  out.emplace_back(kStl, stl);
  out.emplace_back(kStl, binary_stl);
  return out;
}

TEST(MeshIoFuzzCorpus, SeedsAndTheirMutationsKeepThePromises) {
  const auto corpus = seeds();
  ASSERT_EQ(corpus.size(), 5u);
  // Every seed is a valid cube, so the mutations start from files that parse.
  testing::TempDir dir;
  for (std::size_t i = 0; i < corpus.size(); ++i) {
    static const char* const kExt[] = {".ply", ".obj", ".stl"};
    const std::string path = (dir / ("seed" + std::to_string(i) + kExt[int(corpus[i].first)])).string();
    std::ofstream(path, std::ios::binary) << corpus[i].second;
    EXPECT_EQ(load_mesh(path).triangles.size(), 12u) << path;
  }
  std::mt19937 rng(20261213);
  for (const auto& [format, file] : corpus) {
    run(format, file);
    for (int i = 0; i < 300; ++i) {
      std::string m = file;
      for (int k = 0, n = 1 + static_cast<int>(rng() % 3); k < n; ++k) m = mutate(m, rng);
      run(format, m);
      run(static_cast<char>((format + 1) % 3), m);  // the same bytes read as another format
    }
  }
}

TEST(MeshIoFuzzCorpus, SharedMeshesAndTheirMutationsKeepThePromises) {
  AUVKIT_REQUIRE_SHARED(file, "meshes/sip_BigBen.stl");
  const std::string stl = read_file(file.string());
  std::mt19937 rng(7);
  for (int i = 0; i < 40; ++i) run(kStl, mutate(stl, rng));
}

}  // namespace
}  // namespace auvkit::eval
