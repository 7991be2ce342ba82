// libFuzzer entry point for the graph-file readers (read_g2o, read_toro, read_isam). The first byte picks
// the format (g2o, TORO, iSAM), the rest is the file. Under ctest, tests/graph_io_fuzz_test.cpp runs it
// over small graphs of every format and fixed-seed mutations of them.
//
// Besides not crashing, it checks what the readers promise on any input:
//  - they throw nothing but core::InputError;
//  - a graph they return has finite, unit-quaternion poses, every edge and observation names existing
//    vertices, and every information matrix is finite and sized for the graph's dimension;
//  - writing that graph as g2o and reading it back gives the same numbers of vertices and factors.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <string>

#include "core/error.h"
#include "posegraph/graph_io.h"

namespace {

using namespace auvkit;
using namespace auvkit::posegraph;

[[noreturn]] void violated(const char* what) {
  std::fprintf(stderr, "fuzz_graph_io: invariant violated: %s\n", what);
  std::abort();
}

bool finite_pose(const geo::Pose3& T) {
  return T.p_m.allFinite() && T.q.coeffs().allFinite() && std::abs(T.q.norm() - 1.0) < 1e-9;
}

void check(const PoseGraph& g) {
  const int n = tangent_dim(g.dimension());
  for (const auto& v : g.poses())
    if (!finite_pose(v.T_world_body)) violated("a pose is not finite or not a unit quaternion");
  for (const auto& l : g.landmarks())
    if (!l.p_world_m.allFinite()) violated("a landmark is not finite");
  for (const auto& e : g.edges) {
    if (!g.find_pose(e.from) || !g.find_pose(e.to)) violated("an edge names a missing pose");
    if (!finite_pose(e.T_from_to)) violated("an edge measurement is not finite");
    if (e.information.rows() != n || e.information.cols() != n)
      violated("an information matrix has the wrong size");
    if (!e.information.allFinite()) violated("an information matrix is not finite");
  }
  for (const auto& o : g.observations) {
    if (!g.find_pose(o.pose) || !g.find_landmark(o.landmark))
      violated("an observation names a missing vertex");
    if (!o.p_body_m.allFinite() || !o.information.allFinite()) violated("an observation is not finite");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  static const GraphFormat kFormats[] = {GraphFormat::kG2o, GraphFormat::kToro, GraphFormat::kIsam};
  const GraphFormat format = kFormats[data[0] % 3];
  std::istringstream in(std::string(reinterpret_cast<const char*>(data + 1), size - 1));
  PoseGraph graph;
  try {
    graph = read_graph(in, "fuzz", format);
  } catch (const core::InputError&) {
    return 0;  // damaged input, reported: fine
  } catch (...) {
    violated("a reader threw something other than core::InputError");
  }
  check(graph);
  try {
    std::stringstream written;
    write_g2o(graph, written);
    const PoseGraph back = read_g2o(written, "fuzz-written");
    if (back.poses().size() != graph.poses().size() || back.edges.size() != graph.edges.size() ||
        back.landmarks().size() != graph.landmarks().size() ||
        back.observations.size() != graph.observations.size())
      violated("the g2o round trip changed the graph's size");
    check(back);
  } catch (const core::InputError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    violated("a graph the reader accepted, written as g2o, does not read back");
  }
  return 0;
}
