// Initialisation (posegraph/initialization.h). Synthetic graphs whose poses are known by construction
// (exact measurements T_i^-1 T_j of generated poses) must be recovered to rounding; with noise, chordal
// must be far better than odometry by the SE-Sync objective; on the benchmark files, chordal must bring F
// down by orders of magnitude from the file's own (odometry) guess, whose F the note §4 gives.
#include "posegraph/initialization.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <istream>
#include <numbers>
#include <random>
#include <string>

#include "core/error.h"
#include "posegraph/objective.h"
#include "testing/testing.h"

namespace auvkit::posegraph {

namespace init_test_support {  // objective_test.cpp
PoseGraph parse_g2o(std::istream& in, const std::string& name);
PoseGraph read_g2o(const std::filesystem::path& path);
}  // namespace init_test_support

namespace {

using init_test_support::read_g2o;
using Method = InitializationOptions::Method;

struct Rng {
  explicit Rng(std::uint64_t seed) : engine(seed) {}
  double normal() { return n(engine); }
  std::size_t index(std::size_t size) {
    return std::uniform_int_distribution<std::size_t>(0, size - 1)(engine);
  }
  Eigen::Quaterniond rotation() {
    return Eigen::Quaterniond(normal(), normal(), normal(), normal()).normalized();
  }
  std::mt19937_64 engine;
  std::normal_distribution<double> n{0.0, 1.0};
};

// Small rotation of about sigma_rad per axis.
Eigen::Quaterniond perturbation(Rng& rng, double sigma_rad) {
  const Eigen::Vector3d w = sigma_rad * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
  if (w.norm() == 0.0) return Eigen::Quaterniond::Identity();
  return Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()));
}

// Truth: poses on a torus (rings x per_ring), each with an arbitrary orientation (3-D) or yaw (2-D).
// Edges: the odometry chain 0->1->...->n-1, plus `loops` random pairs. Measurements are exact unless
// sigma_t / sigma_r > 0 (noise on every measurement). Information: 100 I (translation), 400 I (rotation).
struct Synthetic {
  PoseGraph graph;
  std::vector<geo::Pose3> truth;
};

Synthetic make_torus(Dimension dim, int rings, int per_ring, int loops, double sigma_t, double sigma_r,
                     std::uint64_t seed) {
  Rng rng(seed);
  Synthetic s{PoseGraph(dim), {}};
  const int n = rings * per_ring;
  for (int k = 0; k < n; ++k) {
    const double u = 2.0 * std::numbers::pi * (k % per_ring) / per_ring;
    const double v = 2.0 * std::numbers::pi * (k / per_ring) / rings;
    geo::Pose3 T;
    if (dim == Dimension::k2) {
      // A planar spiral of rings: radius grows by ring.
      const double r = 10.0 + 3.0 * (k / per_ring);
      T = planar_pose(r * std::cos(u), r * std::sin(u), u + 0.3 * rng.normal());
    } else {
      T.p_m = Eigen::Vector3d((20 + 5 * std::cos(u)) * std::cos(v), (20 + 5 * std::cos(u)) * std::sin(v),
                              5 * std::sin(u));
      T.q = rng.rotation();
    }
    s.truth.push_back(T);
    PoseVertex vertex;
    vertex.id = 100 + k;                              // ids need not be slots
    vertex.T_world_body = k == 0 ? T : geo::Pose3{};  // garbage start except the anchor
    s.graph.add_pose(vertex);
  }
  const int tdim = tangent_dim(dim);
  auto add_edge = [&](int i, int j, EdgeKind kind) {
    RelativePoseEdge e;
    e.from = 100 + i;
    e.to = 100 + j;
    e.kind = kind;
    geo::Pose3 z = geo::relative(s.truth[i], s.truth[j]);
    if (sigma_t > 0 || sigma_r > 0) {
      if (dim == Dimension::k2) {
        z = planar_pose(z.p_m.x() + sigma_t * rng.normal(), z.p_m.y() + sigma_t * rng.normal(),
                        yaw_of(z.q) + sigma_r * rng.normal());
      } else {
        z.p_m += sigma_t * Eigen::Vector3d(rng.normal(), rng.normal(), rng.normal());
        z.q = (z.q * perturbation(rng, sigma_r)).normalized();
      }
    }
    e.T_from_to = z;
    e.information = Eigen::MatrixXd::Identity(tdim, tdim);
    const int d = dim == Dimension::k2 ? 2 : 3;
    e.information.topLeftCorner(d, d) *= 100.0;
    e.information.bottomRightCorner(tdim - d, tdim - d) *= 400.0;
    s.graph.edges.push_back(e);
  };
  for (int k = 0; k + 1 < n; ++k) add_edge(k, k + 1, EdgeKind::kOdometry);
  for (int l = 0; l < loops; ++l) {
    const int i = static_cast<int>(rng.index(n));
    int j = static_cast<int>(rng.index(n));
    if (j == i) j = (i + n / 2) % n;
    add_edge(i, j, EdgeKind::kLoopClosure);
  }
  return s;
}

// Largest translation (m) and rotation (rad) difference to the truth.
std::pair<double, double> max_error(const Synthetic& s) {
  double dt = 0.0, dr = 0.0;
  for (std::size_t k = 0; k < s.truth.size(); ++k) {
    const geo::Pose3& T = s.graph.poses()[k].T_world_body;
    dt = std::max(dt, (T.p_m - s.truth[k].p_m).norm());
    dr = std::max(dr, T.q.angularDistance(s.truth[k].q));
  }
  return {dt, dr};
}

InitializationOptions with(Method method) {
  InitializationOptions o;
  o.method = method;
  return o;
}

TEST(InitializationOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_EQ(InitializationOptions{}.check(), std::nullopt);
  InitializationOptions o;
  o.max_unreached_examples = 0;
  ASSERT_TRUE(o.check().has_value());
  EXPECT_EQ(*o.check(), "init.max_unreached_examples = 0, must be >= 1");
  PoseGraph graph;
  EXPECT_THROW(initialize(graph, o), core::UsageError);
}

TEST(Initialization, NoiseFreeGraphsAreRecoveredExactly) {
  for (const Dimension dim : {Dimension::k3, Dimension::k2}) {
    for (const Method method : {Method::kChordal, Method::kSpanningTree, Method::kOdometry}) {
      Synthetic s = make_torus(dim, 8, 25, 60, 0.0, 0.0, 3);
      const InitializationReport report = initialize(s.graph, with(method));
      const auto [dt, dr] = max_error(s);
      const std::string label = method_name(method) + (dim == Dimension::k2 ? " 2-D" : " 3-D");
      EXPECT_LT(dt, 1e-9) << label;
      EXPECT_LT(dr, 1e-9) << label;
      EXPECT_EQ(report.method, method_name(method));
      EXPECT_EQ(report.poses_initialised, 199u) << label;
      EXPECT_EQ(report.anchors, 1u);
      EXPECT_EQ(report.unreached, 0u);
      EXPECT_NEAR(sesync_objective(s.graph).total, 0.0, 1e-12) << label;
      if (dim == Dimension::k2) {
        // Planar results stay planar: z = 0 and rotation about z only (unit q with x = y = 0).
        for (const PoseVertex& v : s.graph.poses()) {
          EXPECT_EQ(v.T_world_body.p_m.z(), 0.0);
          EXPECT_NEAR(v.T_world_body.q.x(), 0.0, 1e-15);
          EXPECT_NEAR(v.T_world_body.q.y(), 0.0, 1e-15);
        }
      }
    }
  }
}

TEST(Initialization, ChordalWithNoiseIsFarBelowOdometry) {
  for (const Dimension dim : {Dimension::k3, Dimension::k2}) {
    Synthetic odo = make_torus(dim, 10, 50, 300, 0.05, 0.02, 5);
    Synthetic cho = odo;
    initialize(odo.graph, with(Method::kOdometry));
    initialize(cho.graph, with(Method::kChordal));
    const double f_odometry = sesync_objective(odo.graph).total;
    const double f_chordal = sesync_objective(cho.graph).total;
    std::printf("noisy %s torus: F odometry %.6g, chordal %.6g\n", dim == Dimension::k2 ? "2-D" : "3-D",
                f_odometry, f_chordal);
    EXPECT_LT(f_chordal, 0.05 * f_odometry);
  }
}

TEST(Initialization, UnweightedChordalAlsoRecoversNoiseFreePoses) {
  Synthetic s = make_torus(Dimension::k3, 5, 20, 30, 0.0, 0.0, 9);
  InitializationOptions o;
  o.chordal_weighted = false;
  initialize(s.graph, o);
  const auto [dt, dr] = max_error(s);
  EXPECT_LT(dt, 1e-9);
  EXPECT_LT(dr, 1e-9);
}

TEST(Initialization, FixedPosesAreKeptAndAnchorTheGauge) {
  for (const Method method : {Method::kChordal, Method::kSpanningTree}) {
    Synthetic s = make_torus(Dimension::k3, 4, 20, 20, 0.0, 0.0, 13);
    // Pose 0 (slot 0) gets a wrong value but is not fixed; poses 10 and 50 are fixed at the truth.
    s.graph.poses()[0].T_world_body = geo::Pose3{};
    for (const int k : {10, 50}) {
      s.graph.poses()[k].T_world_body = s.truth[k];
      s.graph.poses()[k].fixed = true;
    }
    const geo::Pose3 fixed10 = s.graph.poses()[10].T_world_body;
    const InitializationReport report = initialize(s.graph, with(method));
    EXPECT_EQ(report.anchors, 2u);
    EXPECT_EQ(report.poses_initialised, 78u);
    EXPECT_EQ(s.graph.poses()[10].T_world_body.p_m, fixed10.p_m);  // bit for bit
    EXPECT_EQ(s.graph.poses()[10].T_world_body.q.coeffs(), fixed10.q.coeffs());
    const auto [dt, dr] = max_error(s);  // includes pose 0, now set from the fixed ones
    EXPECT_LT(dt, 1e-9) << method_name(method);
    EXPECT_LT(dr, 1e-9) << method_name(method);
  }
}

TEST(Initialization, DisconnectedPosesAreReportedAndUntouched) {
  Synthetic s = make_torus(Dimension::k2, 2, 10, 0, 0.0, 0.0, 17);
  // Cut the chain between poses 11 and 12 (edge index 11): poses 12..19 lose their link to the anchor.
  s.graph.edges.erase(s.graph.edges.begin() + 11);
  const geo::Pose3 marker = planar_pose(7.0, 8.0, 0.5);
  for (int k = 12; k < 20; ++k) s.graph.poses()[k].T_world_body = marker;
  for (const Method method : {Method::kChordal, Method::kSpanningTree, Method::kOdometry}) {
    PoseGraph graph = s.graph;
    InitializationOptions o = with(method);
    o.max_unreached_examples = 3;
    const InitializationReport report = initialize(graph, o);
    EXPECT_EQ(report.unreached, 8u);
    EXPECT_EQ(report.poses_initialised, 11u);
    EXPECT_EQ(report.unreached_examples, (std::vector<Key>{112, 113, 114}));
    for (int k = 12; k < 20; ++k) EXPECT_TRUE(geo::is_approx(graph.poses()[k].T_world_body, marker, 0, 0));
    for (int k = 0; k < 12; ++k)
      EXPECT_TRUE(geo::is_approx(graph.poses()[k].T_world_body, s.truth[k], 1e-9, 1e-9)) << k;
  }
}

// A triangle 0->1->2 with a direct edge 0->2 whose measurement disagrees by 1 m.
PoseGraph triangle(double direct_information, EdgeKind direct_kind) {
  PoseGraph graph(Dimension::k2);
  for (Key id : {0, 1, 2}) graph.add_pose({id, planar_pose(0, 0, 0), false, std::nullopt});
  auto edge = [&](Key a, Key b, geo::Pose3 z, double info, EdgeKind kind) {
    RelativePoseEdge e;
    e.from = a;
    e.to = b;
    e.T_from_to = z;
    e.information = info * Eigen::Matrix3d::Identity();
    e.kind = kind;
    graph.edges.push_back(e);
  };
  edge(0, 1, planar_pose(1, 0, std::numbers::pi / 2), 100, EdgeKind::kOdometry);
  edge(1, 2, planar_pose(1, 0, 0), 100, EdgeKind::kOdometry);
  edge(0, 2, planar_pose(1, 2, std::numbers::pi / 2), direct_information, direct_kind);  // chain says (1, 1)
  return graph;
}

TEST(Initialization, SpanningTreeFollowsTheLeastUncertainPath) {
  // Direct edge covariance trace 3/1 = 3 > path 0->1->2 (2 x 3/100): the tree takes the path, pose 2 = (1,
  // 1).
  PoseGraph graph = triangle(1.0, EdgeKind::kLoopClosure);
  initialize(graph, with(Method::kSpanningTree));
  EXPECT_TRUE(
      geo::is_approx(graph.poses()[2].T_world_body, planar_pose(1, 1, std::numbers::pi / 2), 1e-12, 1e-12));
  // A precise direct edge (trace 3e-4) wins: pose 2 = (1, 2).
  graph = triangle(1e4, EdgeKind::kLoopClosure);
  initialize(graph, with(Method::kSpanningTree));
  EXPECT_TRUE(
      geo::is_approx(graph.poses()[2].T_world_body, planar_pose(1, 2, std::numbers::pi / 2), 1e-12, 1e-12));
  // Odometry ignores the precise loop closure and composes the chain.
  graph = triangle(1e4, EdgeKind::kLoopClosure);
  initialize(graph, with(Method::kOdometry));
  EXPECT_TRUE(
      geo::is_approx(graph.poses()[2].T_world_body, planar_pose(1, 1, std::numbers::pi / 2), 1e-12, 1e-12));
  // Backwards traversal: reverse the edge 1->2 as 2->1 with the inverse measurement, same result.
  graph = triangle(1.0, EdgeKind::kLoopClosure);
  graph.edges[1] = {
      2, 1, planar_pose(1, 0, 0).inverse(), 100 * Eigen::Matrix3d::Identity(), EdgeKind::kOdometry, {}};
  initialize(graph, with(Method::kSpanningTree));
  EXPECT_TRUE(
      geo::is_approx(graph.poses()[2].T_world_body, planar_pose(1, 1, std::numbers::pi / 2), 1e-12, 1e-12));
}

TEST(Initialization, LandmarksComeFromTheirFirstObservation) {
  Synthetic s = make_torus(Dimension::k3, 2, 10, 0, 0.0, 0.0, 19);
  s.graph.add_landmark({500, Eigen::Vector3d::Zero()});
  s.graph.add_landmark({501, Eigen::Vector3d(9, 9, 9)});
  const Eigen::Vector3d p_body(2.0, -1.0, 0.5);
  s.graph.observations.push_back({105, 500, p_body, Eigen::Matrix3d::Identity(), {}});
  s.graph.observations.push_back({107, 500, Eigen::Vector3d(50, 0, 0), Eigen::Matrix3d::Identity(), {}});
  const InitializationReport report = initialize(s.graph);
  EXPECT_EQ(report.landmarks_initialised, 1u);
  EXPECT_LT((s.graph.find_landmark(500)->p_world_m - s.truth[5] * p_body).norm(), 1e-9);
  EXPECT_EQ(s.graph.find_landmark(501)->p_world_m, Eigen::Vector3d(9, 9, 9));  // never observed
  s.graph.observations.push_back({999, 500, p_body, Eigen::Matrix3d::Identity(), {"obs.txt", 3}});
  try {
    initialize(s.graph);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("observation 999->500 names pose 999"), std::string::npos)
        << e.what();
  }
}

TEST(Initialization, EdgeNamingMissingPoseIsAnInputError) {
  PoseGraph graph = triangle(1.0, EdgeKind::kLoopClosure);
  graph.edges[2].to = 7;
  graph.edges[2].source = {"tri.g2o", 3};
  try {
    initialize(graph);
    FAIL() << "expected InputError";
  } catch (const core::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("edge 0->7 (tri.g2o:3)"), std::string::npos) << e.what();
  }
}

// Chordal on the benchmark files, from the file's own guess (composed odometry). F at the guess is the
// note's §4 value (checked in objective_test). Where SE-Sync's certified optimum is known (issue 7:
// torus3D 24230, sphere2500 1687, garage 1.263, city10000 638.6) F_chordal must lie between it (nothing
// can be below the global optimum) and a measured margin above it (chordal measured 1.8 %, 17 %, 12 %,
// 12 % above); elsewhere F_chordal < ratio x F_guess. A broken relaxation would miss these by orders of
// magnitude. Prints the values and times for the report.
struct RealCase {
  const char* file;
  double optimum;        // SE-Sync's certified optimum of F (issue 7), 0 when not known
  double above_optimum;  // allowed F_chordal / optimum
  double ratio;          // allowed F_chordal / F_guess
};

TEST(Initialization, ChordalOnBenchmarksIsCloseToTheOptimum) {
  const RealCase cases[] = {
      {"posegraph/se-sync/torus3D.g2o", 24230, 1.05, 0.01},
      {"posegraph/se-sync/sphere2500.g2o", 1687, 1.25, 0.01},
      {"posegraph/se-sync/parking-garage.g2o", 1.263, 1.25, 0.01},
      {"posegraph/se-sync/city10000.g2o", 638.6, 1.25, 0.01},
      {"posegraph/se-sync/intel.g2o", 0, 0, 0.2},     // measured 53.39 from 588.6
      {"posegraph/se-sync/cubicle.g2o", 0, 0, 0.01},  // measured 834.7 from 5.08e6
  };
  for (const RealCase& c : cases) {
    AUVKIT_REQUIRE_SHARED(path, c.file);
    PoseGraph graph = read_g2o(path);
    const double f_guess = sesync_objective(graph).total;
    const InitializationReport report = initialize(graph);
    const SeSyncObjective f = sesync_objective(graph);
    std::printf("%s: F guess %.8g, chordal %.8g (rotation %.6g, translation %.6g; chi2 %.8g), %.3f s\n",
                c.file, f_guess, f.total, f.rotation, f.translation, chi2(graph), report.seconds);
    EXPECT_LT(f.total, c.ratio * f_guess) << c.file;
    if (c.optimum > 0) {
      // The optima are quoted to 4 digits; allow that rounding below.
      EXPECT_GT(f.total, c.optimum * (1 - 5e-4)) << c.file;
      EXPECT_LT(f.total, c.optimum * c.above_optimum) << c.file;
    }
    EXPECT_EQ(report.unreached, 0u);
    EXPECT_EQ(report.poses_initialised, graph.poses().size() - 1);
  }
}

// The spanning tree on torus3D (uniform information, so a shortest-hop tree) uses loop closures to cut
// the odometry chain's drift: F must fall below the file's odometry guess.
TEST(Initialization, SpanningTreeOnTorusBeatsOdometry) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/se-sync/torus3D.g2o");
  PoseGraph graph = read_g2o(path);
  const double f_guess = sesync_objective(graph).total;
  PoseGraph odometry = graph;
  initialize(odometry, with(Method::kOdometry));
  const double f_odometry = sesync_objective(odometry).total;
  const InitializationReport report = initialize(graph, with(Method::kSpanningTree));
  const double f_tree = sesync_objective(graph).total;
  std::printf("torus3D: F file guess %.8g, odometry %.8g, spanning tree %.8g (%.3f s)\n", f_guess, f_odometry,
              f_tree, report.seconds);
  // The file's vertices are the composed odometry (note §4), written with 6-7 digits, so re-composing
  // it gives the same F to about 1e-6 (measured 8e-7).
  EXPECT_NEAR(f_odometry, f_guess, 1e-5 * f_guess);
  EXPECT_LT(f_tree, f_guess);
}

}  // namespace
}  // namespace auvkit::posegraph
