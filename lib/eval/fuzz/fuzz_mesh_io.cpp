// libFuzzer entry point for the mesh readers (load_mesh). The first byte picks the format (PLY, OBJ, STL),
// the rest is the file, written to a temporary file because load_mesh reads paths. Under ctest,
// tests/mesh_io_fuzz_test.cpp runs it over small meshes of every format and fixed-seed mutations of them.
//
// Besides not crashing, it checks what load_mesh promises on any input:
//  - it throws nothing but core::InputError;
//  - a mesh it returns has finite vertices and every triangle index in range.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/error.h"
#include "eval/mesh_io.h"

namespace {

[[noreturn]] void violated(const char* what) {
  std::fprintf(stderr, "fuzz_mesh_io: invariant violated: %s\n", what);
  std::abort();
}

std::string scratch_path(const char* ext) {
  static const std::filesystem::path dir = std::filesystem::temp_directory_path();
  return (dir / ("auvkit_fuzz_mesh_" + std::to_string(::getpid()) + "." + ext)).string();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const char* const kExtensions[] = {"ply", "obj", "stl"};
  const std::string path = scratch_path(kExtensions[data[0] % 3]);
  {
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data + 1), static_cast<std::streamsize>(size - 1));
  }
  try {
    const auvkit::eval::TriangleMesh mesh = auvkit::eval::load_mesh(path);
    for (const auto& v : mesh.vertices_m)
      if (!v.allFinite()) violated("a vertex is not finite");
    for (const auto& t : mesh.triangles)
      for (uint32_t k : t)
        if (k >= mesh.vertices_m.size()) violated("a triangle index is out of range");
  } catch (const auvkit::core::InputError&) {
    // Damaged input, reported: fine.
  } catch (...) {
    violated("load_mesh threw something other than core::InputError");
  }
  std::remove(path.c_str());
  return 0;
}
