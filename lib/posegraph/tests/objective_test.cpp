// The SE-Sync objective and chi2 (posegraph/objective.h) against values established independently:
// the worked examples of docs/slam/objective.md (computed by a separate python script written from
// SE-Sync's reader, not by this code), closed forms, and F at the benchmark files' own initial guesses (the
// same script). The files are read by the minimal g2o reader below, written for these tests from the
// grammar (note formats_and_ceres.md §1.1-1.2), independently of posegraph/graph_io.
#include "posegraph/objective.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "core/error.h"
#include "testing/testing.h"

namespace auvkit::posegraph {

// Shared with initialization_test.cpp (same test binary).
namespace init_test_support {

// Reads VERTEX_SE2 / EDGE_SE2 / VERTEX_SE3:QUAT / EDGE_SE3:QUAT lines; information upper-triangular
// row-major; an edge with to == from + 1 is odometry. Throws std::runtime_error naming file:line otherwise.
PoseGraph parse_g2o(std::istream& in, const std::string& name) {
  PoseGraph graph;
  bool dimension_set = false;
  auto set_dimension = [&](Dimension d, std::size_t line) {
    if (dimension_set && graph.dimension() != d)
      throw std::runtime_error(name + ":" + std::to_string(line) + ": mixed 2-D and 3-D records");
    graph.set_dimension(d);
    dimension_set = true;
  };
  auto read_information = [](std::istringstream& s, int n) {
    Eigen::MatrixXd info(n, n);
    for (int r = 0; r < n; ++r)
      for (int c = r; c < n; ++c) {
        s >> info(r, c);
        info(c, r) = info(r, c);
      }
    return info;
  };
  std::string text;
  std::size_t line = 0;
  while (std::getline(in, text)) {
    ++line;
    std::istringstream s(text);
    std::string tag;
    if (!(s >> tag)) continue;  // blank line
    if (tag == "VERTEX_SE2") {
      set_dimension(Dimension::k2, line);
      PoseVertex v;
      double x, y, th;
      s >> v.id >> x >> y >> th;
      v.T_world_body = planar_pose(x, y, th);
      if (!s) throw std::runtime_error(name + ":" + std::to_string(line) + ": short VERTEX_SE2");
      graph.add_pose(v);
    } else if (tag == "VERTEX_SE3:QUAT") {
      set_dimension(Dimension::k3, line);
      PoseVertex v;
      double x, y, z, qx, qy, qz, qw;
      s >> v.id >> x >> y >> z >> qx >> qy >> qz >> qw;
      if (!s) throw std::runtime_error(name + ":" + std::to_string(line) + ": short VERTEX_SE3:QUAT");
      v.T_world_body.p_m = Eigen::Vector3d(x, y, z);
      v.T_world_body.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
      graph.add_pose(v);
    } else if (tag == "EDGE_SE2") {
      set_dimension(Dimension::k2, line);
      RelativePoseEdge e;
      double dx, dy, dth;
      s >> e.from >> e.to >> dx >> dy >> dth;
      e.T_from_to = planar_pose(dx, dy, dth);
      e.information = read_information(s, 3);
      if (!s) throw std::runtime_error(name + ":" + std::to_string(line) + ": short EDGE_SE2");
      e.kind = e.to == e.from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoopClosure;
      e.source = {name, line};
      graph.edges.push_back(e);
    } else if (tag == "EDGE_SE3:QUAT") {
      set_dimension(Dimension::k3, line);
      RelativePoseEdge e;
      double x, y, z, qx, qy, qz, qw;
      s >> e.from >> e.to >> x >> y >> z >> qx >> qy >> qz >> qw;
      e.T_from_to.p_m = Eigen::Vector3d(x, y, z);
      e.T_from_to.q = Eigen::Quaterniond(qw, qx, qy, qz).normalized();
      e.information = read_information(s, 6);
      if (!s) throw std::runtime_error(name + ":" + std::to_string(line) + ": short EDGE_SE3:QUAT");
      e.kind = e.to == e.from + 1 ? EdgeKind::kOdometry : EdgeKind::kLoopClosure;
      e.source = {name, line};
      graph.edges.push_back(e);
    } else {
      throw std::runtime_error(name + ":" + std::to_string(line) + ": unsupported record " + tag);
    }
  }
  return graph;
}

PoseGraph read_g2o(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  return parse_g2o(in, path.filename().string());
}

}  // namespace init_test_support

namespace {

using init_test_support::parse_g2o;
using init_test_support::read_g2o;

PoseGraph from_text(const std::string& text) {
  std::istringstream in(text);
  return parse_g2o(in, "test.g2o");
}

// Note §2.1: three planar poses, two isotropic edges and one anisotropic one.
PoseGraph worked_example_2d() {
  return from_text(
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_SE2 1 1.0 0.0 0.1\n"
      "VERTEX_SE2 2 1.9 0.6 0.25\n"
      "EDGE_SE2 0 1 1.02 0.03 0.12 100 0 0 100 0 400\n"
      "EDGE_SE2 1 2 0.95 0.45 0.14 100 0 0 100 0 400\n"
      "EDGE_SE2 0 2 1.85 0.70 0.24 25 0 0 100 0 100\n");
}

// Two poses, one edge: rotation error 0.3 rad about (0.48, -0.6, 0.64), translation error
// (0.1, -0.2, 0.3), information diag(100 I3, 400 I3).
constexpr const char* kTwoPose3d =
    "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
    "VERTEX_SE3:QUAT 1 1.1 -0.2 0.3 0.07173030358732763 -0.08966287948415953 0.0956404047831035 "
    "0.9887710779360422\n"
    "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 100.0 0.0 0.0 0.0 0.0 0.0 100.0 0.0 0.0 0.0 0.0 100.0 0.0 0.0 0.0 "
    "400.0 0.0 0.0 400.0 0.0 400.0\n";

TEST(SeSyncObjective, WorkedExample2dMatchesTheNote) {
  const PoseGraph graph = worked_example_2d();
  const SeSyncObjective f = sesync_objective(graph);
  EXPECT_EQ(f.edges, 3u);
  // Note §2.1 table: F = 1.379548563; translation 0.13 + 0.3295601 + 0.5 (tau = 100, 100, 40; the
  // table's |dt|^2 have 7 digits).
  EXPECT_NEAR(f.total, 1.379548563, 1e-9);
  EXPECT_NEAR(f.translation, 0.9595601, 1e-7);
  // The same by hand: dt = t_j - t_i - R(theta_i) t~ for each edge.
  auto dt2 = [](double xi, double yi, double thi, double xj, double yj, double mx, double my) {
    const double ex = xj - xi - (std::cos(thi) * mx - std::sin(thi) * my);
    const double ey = yj - yi - (std::sin(thi) * mx + std::cos(thi) * my);
    return ex * ex + ey * ey;
  };
  EXPECT_NEAR(f.translation,
              100 * dt2(0, 0, 0, 1.0, 0.0, 1.02, 0.03) + 100 * dt2(1.0, 0.0, 0.1, 1.9, 0.6, 0.95, 0.45) +
                  40 * dt2(0, 0, 0, 1.9, 0.6, 1.85, 0.70),
              1e-12);
  EXPECT_NEAR(f.rotation, f.total - f.translation, 1e-12);
  // Rotation closed form 8 kappa sin^2(phi/2) with phi = -0.02, 0.01, 0.01 and kappa = 400, 400, 100.
  auto rot = [](double kappa, double phi) { return 8.0 * kappa * std::pow(std::sin(phi / 2.0), 2); };
  EXPECT_NEAR(f.rotation, rot(400, -0.02) + rot(400, 0.01) + rot(100, 0.01), 1e-12);
  // The usual chi2 of the same poses (note §2.1): 0.29 + 0.36956006 + 1.0725.
  EXPECT_NEAR(chi2(graph), 1.73206006, 1e-8);
}

TEST(SeSyncObjective, TwoPose3dEqualsClosedFormAndChi2) {
  const PoseGraph graph = from_text(kTwoPose3d);
  const SeSyncObjective f = sesync_objective(graph);
  // 3-D isotropic: kappa = omega_R / 2, so F = 4 omega_R sin^2(theta/2) + omega_t |delta|^2 (note §2.1).
  const double closed = 4.0 * 400.0 * std::pow(std::sin(0.15), 2) + 100.0 * (0.01 + 0.04 + 0.09);
  EXPECT_NEAR(f.total, 49.7308086995, 1e-9);
  EXPECT_NEAR(f.total, closed, 1e-9);
  EXPECT_NEAR(f.translation, 14.0, 1e-9);
  EXPECT_NEAR(chi2(graph), f.total, 1e-9);
}

TEST(SeSyncObjective, WeightsFollowSeSyncFormulas) {
  RelativePoseEdge e;
  e.information = Eigen::MatrixXd::Zero(6, 6);
  e.information.diagonal() << 1, 2, 4, 100, 200, 400;
  const SeSyncWeights w3 = sesync_weights(e, Dimension::k3);
  EXPECT_NEAR(w3.tau, 3.0 / (1 + 0.5 + 0.25), 1e-12);
  EXPECT_NEAR(w3.kappa, 3.0 / (2.0 * (0.01 + 0.005 + 0.0025)), 1e-12);
  // The cross block is ignored.
  e.information(0, 3) = e.information(3, 0) = 0.5;
  EXPECT_NEAR(sesync_weights(e, Dimension::k3).tau, w3.tau, 1e-12);
  RelativePoseEdge e2;
  e2.information = Eigen::Matrix3d::Identity();
  e2.information(0, 0) = 25;
  e2.information(1, 1) = 100;
  e2.information(2, 2) = 7;
  const SeSyncWeights w2 = sesync_weights(e2, Dimension::k2);
  EXPECT_NEAR(w2.tau, 40.0, 1e-12);   // 2 / (1/25 + 1/100), note §2.1 edge 0->2
  EXPECT_NEAR(w2.kappa, 7.0, 1e-12);  // I33 itself in 2-D
}

// Random global rigid motion applied to every pose.
void move_globally(PoseGraph& graph, std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  geo::Pose3 G;
  if (graph.planar()) {
    G = planar_pose(10 * n(rng), 10 * n(rng), 3 * n(rng));
  } else {
    G.q = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized();
    G.p_m = 10 * Eigen::Vector3d(n(rng), n(rng), n(rng));
  }
  for (PoseVertex& v : graph.poses()) v.T_world_body = G * v.T_world_body;
}

TEST(SeSyncObjective, InvariantUnderGlobalMotion) {
  std::mt19937_64 rng(7);
  for (PoseGraph graph : {worked_example_2d(), from_text(kTwoPose3d)}) {
    const double before = sesync_objective(graph).total;
    const double chi2_before = chi2(graph);
    move_globally(graph, rng);
    EXPECT_NEAR(sesync_objective(graph).total, before, 1e-10 * before);
    EXPECT_NEAR(chi2(graph), chi2_before, 1e-10 * chi2_before);
  }
}

TEST(SeSyncObjective, InvariantUnderGlobalMotionOnRealGraph) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/se-sync/parking-garage.g2o");
  PoseGraph graph = read_g2o(path);
  std::mt19937_64 rng(11);
  const double before = sesync_objective(graph).total;
  move_globally(graph, rng);
  EXPECT_NEAR(sesync_objective(graph).total, before, 1e-10 * before);
}

TEST(SeSyncObjective, MissingVertexNamesTheEdge) {
  PoseGraph graph = worked_example_2d();
  RelativePoseEdge e = graph.edges[0];
  e.to = 5;
  e.source = {"loop.g2o", 42};
  graph.edges.push_back(e);
  try {
    sesync_objective(graph);
    FAIL() << "expected InputError";
  } catch (const core::InputError& error) {
    const std::string what = error.what();
    EXPECT_NE(what.find("edge 0->5 (loop.g2o:42)"), std::string::npos) << what;
    EXPECT_NE(what.find("pose 5"), std::string::npos) << what;
    EXPECT_EQ(error.file(), "loop.g2o");
  }
  EXPECT_THROW(chi2(graph), core::InputError);
}

TEST(SeSyncObjective, SingularBlockNamesTheEdge) {
  PoseGraph graph = worked_example_2d();
  graph.edges[1].information(1, 1) = 0.0;  // translation block [[100, 0], [0, 0]]: tau = 0
  try {
    sesync_objective(graph);
    FAIL() << "expected InputError";
  } catch (const core::InputError& error) {
    EXPECT_NE(std::string(error.what()).find("edge 1->2 (test.g2o:5)"), std::string::npos) << error.what();
  }
  graph = worked_example_2d();
  graph.edges[0].information = Eigen::Matrix2d::Identity();
  EXPECT_THROW(sesync_objective(graph), core::InputError);  // wrong size
}

// F at each file's own vertex values, note §4 (python script sesync_obj.py, independent of this code).
struct FileValue {
  const char* file;
  double F;
  double tolerance;  // half a unit of the last digit the note gives
};

TEST(SeSyncObjective, MatchesNoteAtFileInitialGuesses) {
  const FileValue values[] = {
      {"posegraph/se-sync/torus3D.g2o", 3772248.04, 0.005},
      {"posegraph/se-sync/sphere2500.g2o", 2577260.05, 0.005},
      {"posegraph/se-sync/parking-garage.g2o", 16723.84021, 0.000005},
      {"posegraph/se-sync/intel.g2o", 588.622, 0.0005},
      {"posegraph/se-sync/city10000.g2o", 654605676.0, 0.5},
  };
  for (const FileValue& v : values) {
    AUVKIT_REQUIRE_SHARED(path, v.file);
    const PoseGraph graph = read_g2o(path);
    const SeSyncObjective f = sesync_objective(graph);
    EXPECT_NEAR(f.total, v.F, v.tolerance) << v.file;
    EXPECT_EQ(f.edges, graph.edges.size());
    if (std::string(v.file).find("torus3D") != std::string::npos) {
      // Note §4 rotation/translation split (printed with 6 significant digits) and F = chi2 for
      // isotropic 3-D blocks (§1.3).
      EXPECT_NEAR(f.rotation, 1100560, 5);
      EXPECT_NEAR(f.translation, 2671690, 5);
      EXPECT_NEAR(chi2(graph), f.total, 1e-9 * f.total);
    }
  }
}

}  // namespace
}  // namespace auvkit::posegraph
