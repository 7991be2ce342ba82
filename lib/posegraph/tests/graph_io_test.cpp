// Graph files: counts and numbers on the benchmark graphs (expected values from the files themselves,
// counted with awk over the files in ../shared/data/posegraph, or from its isam/README), hand-computed
// information conversions, round trips through every writer, the iSAM initial guess and the errors.
#include "posegraph/graph_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "core/error.h"
#include "geo/rotation.h"
#include "testing/testing.h"

namespace auvkit::posegraph {
namespace {

PoseGraph parse(const std::string& text, GraphFormat format, GraphReadReport* report = nullptr,
                const ReadOptions& options = {}) {
  std::istringstream in(text);
  return read_graph(in, "test.txt", format, options, report);
}

// The message of the InputError that reading `text` throws ("" when it does not throw).
std::string input_error(const std::string& text, GraphFormat format, const ReadOptions& options = {}) {
  try {
    parse(text, format, nullptr, options);
  } catch (const core::InputError& e) {
    return e.what();
  }
  return "";
}

// |a - b| <= tol * max(1, |a|, |b|): relative for large numbers, absolute below 1 (quaternion entries,
// small offsets).
bool near(double a, double b, double tol) {
  return std::abs(a - b) <= tol * std::max({1.0, std::abs(a), std::abs(b)});
}

::testing::AssertionResult same_pose(const geo::Pose3& a, const geo::Pose3& b, double tol) {
  const double sign = a.q.coeffs().dot(b.q.coeffs()) < 0 ? -1.0 : 1.0;  // q and -q are one rotation
  for (int i = 0; i < 3; ++i)
    if (!near(a.p_m[i], b.p_m[i], tol))
      return ::testing::AssertionFailure() << "p[" << i << "] " << a.p_m[i] << " vs " << b.p_m[i];
  for (int i = 0; i < 4; ++i)
    if (!near(a.q.coeffs()[i], sign * b.q.coeffs()[i], tol))
      return ::testing::AssertionFailure()
             << "q[" << i << "] " << a.q.coeffs()[i] << " vs " << b.q.coeffs()[i];
  return ::testing::AssertionSuccess();
}

::testing::AssertionResult same_matrix(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b, double tol) {
  if (a.rows() != b.rows() || a.cols() != b.cols()) return ::testing::AssertionFailure() << "sizes differ";
  const double scale = std::max(a.cwiseAbs().maxCoeff(), b.cwiseAbs().maxCoeff());
  if ((a - b).cwiseAbs().maxCoeff() > tol * scale)
    return ::testing::AssertionFailure() << "\n" << a << "\nvs\n" << b;
  return ::testing::AssertionSuccess();
}

// Same vertices, edges (ids, measurement, information, kind) and observations, in order.
::testing::AssertionResult same_graph(const PoseGraph& a, const PoseGraph& b, double tol,
                                      bool compare_poses = true) {
  if (a.dimension() != b.dimension()) return ::testing::AssertionFailure() << "dimensions differ";
  if (a.poses().size() != b.poses().size()) return ::testing::AssertionFailure() << "pose counts differ";
  if (a.edges.size() != b.edges.size()) return ::testing::AssertionFailure() << "edge counts differ";
  if (a.landmarks().size() != b.landmarks().size())
    return ::testing::AssertionFailure() << "landmark counts differ";
  if (a.observations.size() != b.observations.size())
    return ::testing::AssertionFailure() << "observation counts differ";
  for (const auto& v : a.poses()) {
    const PoseVertex* w = b.find_pose(v.id);
    if (!w) return ::testing::AssertionFailure() << "pose " << v.id << " missing";
    if (v.fixed != w->fixed) return ::testing::AssertionFailure() << "pose " << v.id << " fixed differs";
    if (compare_poses)
      if (auto r = same_pose(v.T_world_body, w->T_world_body, tol); !r) return r << " at pose " << v.id;
  }
  for (std::size_t i = 0; i < a.edges.size(); ++i) {
    const auto &e = a.edges[i], &f = b.edges[i];
    if (e.from != f.from || e.to != f.to || e.kind != f.kind)
      return ::testing::AssertionFailure() << "edge " << i << " ids or kind differ";
    if (auto r = same_pose(e.T_from_to, f.T_from_to, tol); !r) return r << " at edge " << i;
    if (auto r = same_matrix(e.information, f.information, tol); !r) return r << " at edge " << i;
  }
  for (const auto& l : a.landmarks()) {
    const LandmarkVertex* m = b.find_landmark(l.id);
    if (!m) return ::testing::AssertionFailure() << "landmark " << l.id << " missing";
    for (int k = 0; k < 3; ++k)
      if (!near(l.p_world_m[k], m->p_world_m[k], tol))
        return ::testing::AssertionFailure() << "landmark " << l.id;
  }
  for (std::size_t i = 0; i < a.observations.size(); ++i) {
    const auto &o = a.observations[i], &p = b.observations[i];
    if (o.pose != p.pose || o.landmark != p.landmark)
      return ::testing::AssertionFailure() << "observation " << i;
    if (!o.p_body_m.isApprox(p.p_body_m, tol)) return ::testing::AssertionFailure() << "observation " << i;
    if (auto r = same_matrix(o.information, p.information, tol); !r) return r << " at observation " << i;
  }
  return ::testing::AssertionSuccess();
}

PoseGraph round_trip(const PoseGraph& g, GraphFormat format) {
  std::stringstream s;
  write_graph(g, s, format);
  return read_graph(s, "written", format);
}

// ---------------------------------------------------------------------------------------------------
// Formats and sniffing

TEST(GraphFormat, NamesRoundTripAndUnknownNamesAreUsageErrors) {
  for (const GraphFormat f : {GraphFormat::kG2o, GraphFormat::kToro, GraphFormat::kIsam})
    EXPECT_EQ(parse_graph_format(to_string(f)), f);
  EXPECT_EQ(parse_graph_format("TORO"), GraphFormat::kToro);
  try {
    parse_graph_format("gtsam");
    FAIL() << "no error";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("gtsam"), std::string::npos) << e.what();
  }
}

TEST(GraphFormat, SuffixOrContentDecides) {
  AUVKIT_REQUIRE_SHARED(w100, "posegraph/gtsam/w100.graph");
  AUVKIT_REQUIRE_SHARED(w20000, "posegraph/gtsam/w20000.txt");
  AUVKIT_REQUIRE_SHARED(m3500, "posegraph/mrob/M3500.txt");
  AUVKIT_REQUIRE_SHARED(manhattan, "posegraph/isam/manhattanOlson3500.txt");
  AUVKIT_REQUIRE_SHARED(sphere, "posegraph/isam/sphere2500.txt");
  AUVKIT_REQUIRE_SHARED(toro, "posegraph/risam/csail.toro");
  EXPECT_EQ(graph_format_from_path(w100), GraphFormat::kToro);
  EXPECT_EQ(graph_format_from_path(toro), GraphFormat::kToro);
  // w20000 is EDGE2 only with "3.16228 0 0 3.16228 0 5": as TORO information yy = 0 (not positive
  // definite), so it is iSAM square-root information (notes section 1.3).
  EXPECT_EQ(graph_format_from_path(w20000), GraphFormat::kIsam);
  EXPECT_EQ(graph_format_from_path(m3500), GraphFormat::kToro);      // VERTEX2 first
  EXPECT_EQ(graph_format_from_path(manhattan), GraphFormat::kIsam);  // ODOMETRY
  EXPECT_EQ(graph_format_from_path(sphere), GraphFormat::kIsam);     // EDGE3
  EXPECT_EQ(graph_format_from_path("x/y.g2o"), GraphFormat::kG2o);   // suffix alone, not opened
}

TEST(GraphFormat, SniffingTellsTheEdge2Variants) {
  std::istringstream toro("# comment\n\nEDGE2 0 1 1 0 0 5 0 5 3 0 0\n");
  EXPECT_EQ(sniff_graph_format(toro), GraphFormat::kToro);
  std::istringstream isam("EDGE2 0 1 1 0 0 5 0 0 5 0 3\n");
  EXPECT_EQ(sniff_graph_format(isam), GraphFormat::kIsam);
  std::istringstream g2o("VERTEX_SE2 0 0 0 0\n");
  EXPECT_EQ(sniff_graph_format(g2o), GraphFormat::kG2o);
  std::istringstream none("hello world\n");
  EXPECT_EQ(sniff_graph_format(none), std::nullopt);
}

TEST(GraphFormat, UnknownContentIsAUsageErrorNamingTheFile) {
  testing::TempDir dir;
  const auto path = dir / "mystery.txt";
  std::ofstream(path) << "POSE 1 2 3\n";
  try {
    graph_format_from_path(path);
    FAIL() << "no error";
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("mystery.txt"), std::string::npos) << e.what();
  }
}

// ---------------------------------------------------------------------------------------------------
// Real files: counts (notes section 1.5, isam/README, awk over the files)

TEST(GraphFilesReal, Torus3DHas5000PosesAnd9048Edges) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/se-sync/torus3D.g2o");
  GraphReadReport report;
  const PoseGraph g = read_graph(path, std::nullopt, {}, &report);
  EXPECT_EQ(g.dimension(), Dimension::k3);
  EXPECT_EQ(g.poses().size(), 5000u);
  EXPECT_EQ(g.edges.size(), 9048u);
  EXPECT_FALSE(report.composed_initial_guess);
  EXPECT_EQ(report.skipped_lines(), 0u);
  for (const auto& e : g.edges) ASSERT_EQ(e.information.rows(), 6);
  EXPECT_EQ(g.edges.front().source.line, 5001u);  // after the 5000 VERTEX lines
  EXPECT_EQ(g.edges.front().kind, EdgeKind::kOdometry);
}

TEST(GraphFilesReal, City10000Has10000PosesAnd20687Edges) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/se-sync/city10000.g2o");
  const PoseGraph g = read_graph(path);
  EXPECT_EQ(g.dimension(), Dimension::k2);
  EXPECT_EQ(g.poses().size(), 10000u);
  EXPECT_EQ(g.edges.size(), 20687u);
  // isam/README: 9999 odometry and 10688 loop closings.
  std::size_t odometry = 0;
  for (const auto& e : g.edges) odometry += e.kind == EdgeKind::kOdometry;
  EXPECT_EQ(odometry, 9999u);
  // Its information is "50 0 0 50 0 100" in g2o order (notes 1.4): xx = yy = 50, tt = 100.
  EXPECT_DOUBLE_EQ(g.edges[0].information(0, 0), 50.0);
  EXPECT_DOUBLE_EQ(g.edges[0].information(1, 1), 50.0);
  EXPECT_DOUBLE_EQ(g.edges[0].information(2, 2), 100.0);
}

TEST(GraphFilesReal, CsailToroAndG2oAreTheSameGraph) {
  AUVKIT_REQUIRE_SHARED(toro_path, "posegraph/risam/csail.toro");
  AUVKIT_REQUIRE_SHARED(g2o_path, "posegraph/risam/csail.g2o");
  const PoseGraph toro = read_graph(toro_path);
  const PoseGraph g2o = read_graph(g2o_path);
  EXPECT_EQ(toro.poses().size(), 1045u);
  EXPECT_EQ(toro.edges.size(), 1172u);
  EXPECT_TRUE(same_graph(toro, g2o, 1e-9));
  // The 0 -> 1 edge: TORO "123.488234 -2144.807885 58242.575768 6065.357771 0 0" = xx xy yy tt xt yt.
  EXPECT_DOUBLE_EQ(toro.edges[0].information(1, 1), 58242.575768);
  EXPECT_DOUBLE_EQ(toro.edges[0].information(0, 1), -2144.807885);
  EXPECT_DOUBLE_EQ(toro.edges[0].information(2, 2), 6065.357771);
}

TEST(GraphFilesReal, M3500ToroAndG2oAreTheSameGraph) {
  AUVKIT_REQUIRE_SHARED(toro_path, "posegraph/mrob/M3500.txt");
  AUVKIT_REQUIRE_SHARED(g2o_path, "posegraph/jaxls/input_M3500_g2o.g2o");
  const PoseGraph toro = read_graph(toro_path);
  const PoseGraph g2o = read_graph(g2o_path);
  EXPECT_EQ(toro.poses().size(), 3500u);
  EXPECT_EQ(toro.edges.size(), 5453u);
  // The two files print poses with different digits, so compare edges and information only.
  EXPECT_TRUE(same_graph(toro, g2o, 1e-9, /*compare_poses=*/false));
  for (std::size_t i = 0; i < toro.poses().size(); ++i)
    EXPECT_TRUE(geo::is_approx(toro.poses()[i].T_world_body, g2o.find_pose(toro.poses()[i].id)->T_world_body,
                               1e-5, 1e-5));
}

TEST(GraphFilesReal, W100EquivLinesBecomeStrongIdentityEdges) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/gtsam/w100.graph");
  GraphReadReport report;
  const PoseGraph g = read_graph(path, std::nullopt, {}, &report);
  EXPECT_EQ(g.poses().size(), 100u);
  EXPECT_EQ(g.edges.size(), 340u);  // 300 EDGE2 + 40 EQUIV
  EXPECT_EQ(report.equivalences, 40u);
  // Line 401 of the file is "EQUIV 21 1" (the 100 VERTEX2 and 300 EDGE2 lines come first).
  const RelativePoseEdge& equiv = g.edges[300];
  EXPECT_EQ(equiv.source.line, 401u);
  EXPECT_EQ(equiv.from, 21);
  EXPECT_EQ(equiv.to, 1);
  EXPECT_EQ(equiv.kind, EdgeKind::kLoopClosure);
  EXPECT_TRUE(same_pose(equiv.T_from_to, geo::Pose3::identity(), 0.0));
  EXPECT_TRUE(same_matrix(equiv.information, kEquivInformation * Eigen::Matrix3d::Identity(), 0.0));
  // "EDGE2 1 0 ... 1 0 1 1 0 0" (line 101): TORO order gives the identity information.
  EXPECT_TRUE(same_matrix(g.edges[0].information, Eigen::Matrix3d::Identity(), 0.0));
}

TEST(GraphFilesReal, ManhattanIsamSqrtInformationIsSquared) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/manhattanOlson3500.txt");
  GraphReadReport report;
  const PoseGraph g = read_graph(path, std::nullopt, {}, &report);
  EXPECT_EQ(report.format, GraphFormat::kIsam);
  EXPECT_EQ(g.dimension(), Dimension::k2);
  EXPECT_EQ(g.edges.size(), 5598u);
  EXPECT_EQ(g.poses().size(), 3500u);
  EXPECT_TRUE(report.composed_initial_guess);
  // sqrtinf 44.72135955 on the diagonal -> information 44.72135955^2 = 2000.0000000 (notes 1.5).
  for (const auto& e : g.edges) {
    ASSERT_NEAR(e.information(0, 0), 2000.0, 1e-4);
    ASSERT_NEAR(e.information(2, 2), 2000.0, 1e-4);
    ASSERT_EQ(e.information(0, 1), 0.0);
  }
}

TEST(GraphFilesReal, ManhattanInitialGuessComposesTheOdometry) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/manhattanOlson3500.txt");
  const PoseGraph g = read_graph(path);
  // Independently: the product of every "ODOMETRY i i+1 x y t" measurement, in file order, from the
  // identity.
  std::ifstream in(path);
  std::string tag, text;
  geo::Pose3 T = geo::Pose3::identity();
  Key last = 0;
  while (std::getline(in, text)) {
    std::istringstream fields(text);
    Key i, j;
    double x, y, t;
    fields >> tag >> i >> j >> x >> y >> t;
    if (j != i + 1) continue;
    T = T * planar_pose(x, y, t);
    last = j;
  }
  EXPECT_EQ(last, 3499);
  const PoseVertex* v = g.find_pose(3499);
  ASSERT_NE(v, nullptr);
  EXPECT_TRUE(geo::is_approx(v->T_world_body, T, 1e-9, 1e-9))
      << v->T_world_body.p_m.transpose() << " vs " << T.p_m.transpose() << "; q "
      << v->T_world_body.q.coeffs().transpose() << " vs " << T.q.coeffs().transpose();
  EXPECT_GT(T.p_m.norm(), 10.0);  // the check means something: the trajectory goes somewhere
  EXPECT_TRUE(same_pose(g.find_pose(0)->T_world_body, geo::Pose3::identity(), 0.0));
}

TEST(GraphFilesReal, Sphere2500IsamIs3D) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/sphere2500.txt");
  const PoseGraph g = read_graph(path);
  EXPECT_EQ(g.dimension(), Dimension::k3);
  EXPECT_EQ(g.poses().size(), 2500u);
  EXPECT_EQ(g.edges.size(), 4949u);
  // sqrtinf diagonal 10 10 10 100 100 25 (x y z roll pitch yaw) -> information 100 100 100 1e4 1e4 625.
  Eigen::VectorXd diag(6);
  diag << 100, 100, 100, 1e4, 1e4, 625;
  EXPECT_TRUE(same_matrix(g.edges[0].information, diag.asDiagonal().toDenseMatrix(), 1e-15));
  // First line: "EDGE3 0 1 0.341895 -0.0416997 0.0330394 -0.00305942 0.00822248 0.1802 ..." (roll pitch yaw).
  const Eigen::Quaterniond q = Eigen::AngleAxisd(0.1802, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(0.00822248, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(-0.00305942, Eigen::Vector3d::UnitX());
  EXPECT_TRUE(same_pose(g.edges[0].T_from_to, geo::Pose3{q, {0.341895, -0.0416997, 0.0330394}}, 1e-14));
}

TEST(GraphFilesReal, CityTreesHas100LandmarksAnd4443Observations) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/cityTrees10000.txt");
  GraphReadReport report;
  const PoseGraph g = read_graph(path, std::nullopt, {}, &report);
  EXPECT_EQ(g.poses().size(), 10000u);
  EXPECT_EQ(g.edges.size(), 9999u);
  EXPECT_EQ(g.landmarks().size(), 100u);
  EXPECT_EQ(g.observations.size(), 4443u);
  EXPECT_EQ(report.landmark_key_offset, 10000);  // poses 0..9999
  // First LANDMARK: "LANDMARK 5 11 -2.60167 2.61634 10 0 10" -> landmark 11 starts at T_5 * p.
  const LandmarkObservation& o = g.observations.front();
  EXPECT_EQ(o.pose, 5);
  EXPECT_EQ(o.landmark, 10011);
  EXPECT_DOUBLE_EQ(o.information(0, 0), 100.0);
  EXPECT_DOUBLE_EQ(o.information(1, 1), 100.0);
  EXPECT_DOUBLE_EQ(o.information(2, 2), 1.0);  // the documented z filler
  const Eigen::Vector3d p = g.find_pose(5)->T_world_body * Eigen::Vector3d(-2.60167, 2.61634, 0.0);
  EXPECT_TRUE(g.find_landmark(10011)->p_world_m.isApprox(p, 1e-12));
}

TEST(GraphFilesReal, VictoriaParkMatchesItsReadme) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/victoriaPark.txt");
  const PoseGraph g = read_graph(path);
  // isam/README: 6969 poses, 151 landmarks, 3640 landmark measurements, 6968 odometry constraints.
  EXPECT_EQ(g.poses().size(), 6969u);
  EXPECT_EQ(g.landmarks().size(), 151u);
  EXPECT_EQ(g.observations.size(), 3640u);
  EXPECT_EQ(g.edges.size(), 6968u);
}

TEST(GraphFilesReal, Torus2000PointsHas3DPointObservations) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/torus2000Points.txt");
  const PoseGraph g = read_graph(path);
  EXPECT_EQ(g.dimension(), Dimension::k3);
  EXPECT_EQ(g.edges.size(), 2034u);
  EXPECT_EQ(g.observations.size(), 1039u);
  EXPECT_EQ(g.poses().size(), 1073u);    // distinct ids of the EDGE3 lines (awk)
  EXPECT_EQ(g.landmarks().size(), 20u);  // distinct landmark ids of the POINT3 lines (awk)
  // "POINT3 1 1 -2.46978 -7.28225 -2.35372 10 0 0 10 0 10": information 100 I.
  EXPECT_TRUE(same_matrix(g.observations[0].information, 100.0 * Eigen::Matrix3d::Identity(), 0.0));
}

TEST(GraphFilesReal, W20000ReadsAsIsam) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/gtsam/w20000.txt");
  const PoseGraph g = read_graph(path);
  EXPECT_EQ(g.edges.size(), 26831u);
  EXPECT_EQ(g.poses().size(), 20061u);  // distinct ids (awk)
  // "3.16228 0 0 3.16228 0 5" as sqrtinf: information 3.16228^2 = 10.00001, theta 25.
  EXPECT_NEAR(g.edges[0].information(0, 0), 3.16228 * 3.16228, 1e-12);
  EXPECT_DOUBLE_EQ(g.edges[0].information(2, 2), 25.0);
}

TEST(GraphFilesReal, G2oWithoutVerticesGetsAComposedGuess) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/se-sync/CSAIL.g2o");
  GraphReadReport report;
  const PoseGraph g = read_graph(path, std::nullopt, {}, &report);
  EXPECT_TRUE(report.composed_initial_guess);
  EXPECT_EQ(g.edges.size(), 1172u);
  EXPECT_EQ(g.poses().size(), 1045u);  // distinct ids (awk)
  // First line "EDGE_SE2 0 1 0.082760 0.003050 0.284020 ...": pose 1 is that measurement.
  EXPECT_TRUE(same_pose(g.find_pose(1)->T_world_body, planar_pose(0.082760, 0.003050, 0.284020), 1e-15));
}

// ---------------------------------------------------------------------------------------------------
// Hand-computed conversions

TEST(GraphInformation, G2oSe2IsUpperTriangleRowMajor) {
  const PoseGraph g =
      parse("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0.5 1 2 3 4 5 6\n", GraphFormat::kG2o);
  Eigen::Matrix3d expected;
  expected << 1, 2, 3,  //
      2, 4, 5,          //
      3, 5, 6;          // I13 = 3 lands at (0, 2), the x-theta entry
  EXPECT_TRUE(same_matrix(g.edges[0].information, expected, 0.0));
  EXPECT_NEAR(yaw_of(g.edges[0].T_from_to.q), 0.5, 1e-15);
}

TEST(GraphInformation, ToroOrderIsXxXyYyTtXtYt) {
  const PoseGraph g =
      parse("VERTEX2 0 0 0 0\nVERTEX2 1 1 0 0\nEDGE2 0 1 1 0 0 1 2 3 4 5 6\n", GraphFormat::kToro);
  Eigen::Matrix3d expected;
  expected << 1, 2, 5,  // xx xy xt
      2, 3, 6,          // xy yy yt
      5, 6, 4;          // xt yt tt
  EXPECT_TRUE(same_matrix(g.edges[0].information, expected, 0.0));
}

TEST(GraphInformation, G2oSe3TwentyOneEntries) {
  std::string line = "EDGE_SE3:QUAT 0 1 1 2 3 0 0 0.6 0.8";
  for (int k = 1; k <= 21; ++k) line += " " + std::to_string(k);
  const PoseGraph g = parse(line + "\n", GraphFormat::kG2o);
  const Eigen::MatrixXd& I = g.edges[0].information;
  // UT-RM: row 0 holds 1..6, row 1 holds 7..11, row 2 12..15, row 3 16..18, row 4 19, 20, row 5 21.
  EXPECT_EQ(I(0, 3), 4.0);  // I14: x-rx cross term
  EXPECT_EQ(I(3, 0), 4.0);
  EXPECT_EQ(I(1, 1), 7.0);
  EXPECT_EQ(I(2, 5), 15.0);
  EXPECT_EQ(I(3, 3), 16.0);
  EXPECT_EQ(I(4, 5), 20.0);
  EXPECT_EQ(I(5, 5), 21.0);
  // qx qy qz qw = 0 0 0.6 0.8 (w last): a rotation about z by 2 atan2(0.6, 0.8).
  EXPECT_NEAR(yaw_of(g.edges[0].T_from_to.q), 2 * std::atan2(0.6, 0.8), 1e-15);
}

TEST(GraphInformation, IsamEdge2IsRTransposeR) {
  // R = [2 1 0.5; 0 3 -1; 0 0 4] (sxx sxy sxt syy syt stt). By hand, Omega = R^T R:
  //   (0,0) = 2*2 = 4        (0,1) = 2*1 = 2                (0,2) = 2*0.5 = 1
  //   (1,1) = 1*1 + 3*3 = 10 (1,2) = 1*0.5 + 3*(-1) = -2.5  (2,2) = 0.25 + 1 + 16 = 17.25
  // (Squaring the entries one by one would give 4, 1, 0.25, ...: the check tells the two apart.)
  const PoseGraph g = parse("EDGE2 0 1 1 0 0 2 1 0.5 3 -1 4\n", GraphFormat::kIsam);
  Eigen::Matrix3d expected;
  expected << 4, 2, 1,  //
      2, 10, -2.5,      //
      1, -2.5, 17.25;
  EXPECT_TRUE(same_matrix(g.edges[0].information, expected, 1e-15));
}

TEST(GraphInformation, IsamWriterWritesTheUpperCholeskyFactor) {
  // The inverse of the case above: Omega's upper Cholesky factor is that R again (unique with a
  // positive diagonal), so the file must say "2 1 0.5 3 -1 4".
  PoseGraph g(Dimension::k2);
  RelativePoseEdge e;
  e.from = 0;
  e.to = 1;
  e.T_from_to = planar_pose(1, 0, 0);
  e.information.resize(3, 3);
  e.information << 4, 2, 1, 2, 10, -2.5, 1, -2.5, 17.25;
  g.edges.push_back(e);
  g.add_pose({0, geo::Pose3::identity(), false, std::nullopt});
  g.add_pose({1, planar_pose(1, 0, 0), false, std::nullopt});
  std::stringstream s;
  write_isam(g, s);
  std::istringstream fields(s.str());
  std::string tag;
  Key i, j;
  double x, y, t;
  fields >> tag >> i >> j >> x >> y >> t;
  EXPECT_EQ(tag, "EDGE2");
  const double expected[] = {2, 1, 0.5, 3, -1, 4};
  for (const double want : expected) {
    double have = 0;
    fields >> have;
    EXPECT_NEAR(have, want, 1e-14);
  }
}

TEST(GraphInformation, IsamEdge3WithEightFieldsHasIdentityInformation) {
  const PoseGraph g = parse("EDGE3 0 1 1 0 0 0 0 0.1\n", GraphFormat::kIsam);
  EXPECT_TRUE(same_matrix(g.edges[0].information, Eigen::MatrixXd::Identity(6, 6), 0.0));
  EXPECT_NEAR(geo::roll_pitch_yaw(g.edges[0].T_from_to.q).yaw_rad, 0.1, 1e-15);
}

TEST(GraphInformation, IsamBackwardEdgeIsInvertedAndSwapped) {
  const PoseGraph g =
      parse("EDGE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE2 2 1 1 0 0.5 1 0 0 1 0 1\n", GraphFormat::kIsam);
  ASSERT_EQ(g.edges.size(), 2u);
  EXPECT_EQ(g.edges[1].from, 1);
  EXPECT_EQ(g.edges[1].to, 2);
  EXPECT_EQ(g.edges[1].kind, EdgeKind::kOdometry);
  EXPECT_TRUE(same_pose(g.edges[1].T_from_to, planar_pose(1, 0, 0.5).inverse(), 1e-15));
  // Pose 2 = T_1 * T_1_2 = (1, 0, 0) * inverse(1, 0, 0.5).
  EXPECT_TRUE(same_pose(g.find_pose(2)->T_world_body, planar_pose(1, 0, 0) * planar_pose(1, 0, 0.5).inverse(),
                        1e-15));
}

TEST(GraphLandmarks, G2oPlanarLandmarksFillTheZRowWithOne) {
  const PoseGraph g =
      parse("VERTEX_SE2 0 0 0 0\nVERTEX_XY 7 2 3\nEDGE_SE2_XY 0 7 2 3 10 1 20\nFIX 0\n", GraphFormat::kG2o);
  ASSERT_EQ(g.observations.size(), 1u);
  Eigen::Matrix3d expected;
  expected << 10, 1, 0, 1, 20, 0, 0, 0, 1;
  EXPECT_TRUE(same_matrix(g.observations[0].information, expected, 0.0));
  EXPECT_EQ(g.find_landmark(7)->p_world_m, Eigen::Vector3d(2, 3, 0));
  EXPECT_TRUE(g.find_pose(0)->fixed);
}

TEST(GraphLandmarks, G2oTrackXyzAppliesTheSensorOffset) {
  // Sensor offset: 1 m forward, rotated 90 deg about z (qz = qw = sqrt(0.5)). A point 2 m along the
  // sensor's x is, in the body frame, R_z(90) (2, 0, 0) + (1, 0, 0) = (1, 2, 0); the information
  // diag(1, 4, 9) of the sensor axes becomes diag(4, 1, 9) in the body axes.
  const double h = std::sqrt(0.5);
  const std::string text = "PARAMS_SE3OFFSET 3 1 0 0 0 0 " + std::to_string(h) + " " + std::to_string(h) +
                           "\nVERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\nEDGE_SE3_TRACKXYZ 0 9 3 2 0 0 1 0 0 4 0 9\n";
  const PoseGraph g = parse(text, GraphFormat::kG2o);
  ASSERT_EQ(g.observations.size(), 1u);
  EXPECT_TRUE(g.observations[0].p_body_m.isApprox(Eigen::Vector3d(1, 2, 0), 1e-6));
  EXPECT_TRUE(same_matrix(g.observations[0].information,
                          Eigen::Vector3d(4, 1, 9).asDiagonal().toDenseMatrix(), 1e-6));
  EXPECT_TRUE(
      g.find_landmark(9)->p_world_m.isApprox(Eigen::Vector3d(1, 2, 0), 1e-6));  // from the observation
}

// ---------------------------------------------------------------------------------------------------
// Round trips

TEST(GraphRoundTrip, Torus3DG2oToG2o) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/se-sync/torus3D.g2o");
  const PoseGraph g = read_graph(path);
  EXPECT_TRUE(same_graph(g, round_trip(g, GraphFormat::kG2o), 1e-12));
}

TEST(GraphRoundTrip, CsailToroToToroAndG2oToToroToG2o) {
  AUVKIT_REQUIRE_SHARED(toro_path, "posegraph/risam/csail.toro");
  AUVKIT_REQUIRE_SHARED(g2o_path, "posegraph/risam/csail.g2o");
  const PoseGraph toro = read_graph(toro_path);
  EXPECT_TRUE(same_graph(toro, round_trip(toro, GraphFormat::kToro), 1e-12));
  const PoseGraph g2o = read_graph(g2o_path);
  EXPECT_TRUE(same_graph(g2o, round_trip(round_trip(g2o, GraphFormat::kToro), GraphFormat::kG2o), 1e-12));
}

TEST(GraphRoundTrip, W100KeepsItsEquivalences) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/gtsam/w100.graph");
  const PoseGraph g = read_graph(path);
  std::stringstream s;
  write_toro(g, s);
  GraphReadReport report;
  const PoseGraph back = read_toro(s, "written", {}, &report);
  EXPECT_EQ(report.equivalences, 40u);
  EXPECT_TRUE(same_graph(g, back, 1e-12));
}

TEST(GraphRoundTrip, IsamToIsamWithLandmarks2DAnd3D) {
  AUVKIT_REQUIRE_SHARED(trees, "posegraph/isam/cityTrees10000.txt");
  AUVKIT_REQUIRE_SHARED(points, "posegraph/isam/torus2000Points.txt");
  for (const auto& path : {trees, points}) {
    const PoseGraph g = read_graph(path);
    // Poses are recomposed from the written edges, so they agree to rounding of the composition.
    EXPECT_TRUE(same_graph(g, round_trip(g, GraphFormat::kIsam), 1e-9)) << path;
  }
}

TEST(GraphRoundTrip, Sphere2500IsamToIsamAndG2o) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/isam/sphere2500.txt");
  const PoseGraph g = read_graph(path);
  EXPECT_TRUE(same_graph(g, round_trip(g, GraphFormat::kIsam), 1e-9));
  EXPECT_TRUE(same_graph(g, round_trip(g, GraphFormat::kG2o), 1e-12));
}

TEST(GraphRoundTrip, FileWritersAndUnsupportedContent) {
  PoseGraph g3(Dimension::k3);
  g3.add_pose({0, geo::Pose3::identity(), true, std::nullopt});
  testing::TempDir dir;
  write_graph(g3, dir / "one.g2o", GraphFormat::kG2o);
  EXPECT_TRUE(read_graph(dir / "one.g2o").find_pose(0)->fixed);
  EXPECT_THROW(write_graph(g3, dir / "one.graph", GraphFormat::kToro), core::UsageError);  // 3-D
  g3.depths.push_back(DepthFactor{});
  EXPECT_THROW(write_graph(g3, dir / "two.g2o", GraphFormat::kG2o), core::UsageError);
  EXPECT_THROW(write_graph(PoseGraph(), dir / "no" / "such" / "dir.g2o", GraphFormat::kG2o),
               core::OutputError);
}

// ---------------------------------------------------------------------------------------------------
// Errors name the file and the line

void expect_line_error(const std::string& text, GraphFormat format, int line, const std::string& what,
                       const ReadOptions& options = {}) {
  const std::string message = input_error(text, format, options);
  EXPECT_NE(message.find("test.txt"), std::string::npos) << message;
  EXPECT_NE(message.find("line " + std::to_string(line) + ":"), std::string::npos) << message;
  EXPECT_NE(message.find(what), std::string::npos) << message;
}

TEST(GraphErrors, TruncatedLines) {
  expect_line_error("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0\n", GraphFormat::kG2o, 2, "needs 4 numbers");
  expect_line_error("VERTEX2 0 0 0 0\nEDGE2 0 0 1 1 0 1 0 1 1\n", GraphFormat::kToro, 2, "needs 11 numbers");
  expect_line_error("EDGE3 0 1 1 2 3 0 0 0 1 0 0\n", GraphFormat::kIsam, 1, "needs 8 or 29 numbers");
}

TEST(GraphErrors, NotANumberOrNotFinite) {
  expect_line_error("# c\nVERTEX_SE2 0 0 nan 0\n", GraphFormat::kG2o, 2, "not finite");
  expect_line_error("ODOMETRY 0 1 1 0 0 inf 0 0 1 0 1\n", GraphFormat::kIsam, 1, "not finite");
  expect_line_error("VERTEX_SE2 0 0 abc 0\n", GraphFormat::kG2o, 1, "not a number");
  expect_line_error("VERTEX_SE2 1.5 0 0 0\n", GraphFormat::kG2o, 1, "not an integer id");
}

TEST(GraphErrors, UnknownVertexWhenTheFileHasVertices) {
  expect_line_error("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 0 0 0\n\nEDGE_SE2 0 5 1 0 0 1 0 0 1 0 1\n",
                    GraphFormat::kG2o, 4, "pose 5");
  expect_line_error("VERTEX2 0 0 0 0\nEQUIV 0 3\n", GraphFormat::kToro, 2, "pose 3");
  expect_line_error("VERTEX_SE2 0 0 0 0\nFIX 4\n", GraphFormat::kG2o, 2, "FIX names pose 4");
  // No pose vertices, so pose 1 would be composed, but 1 is a landmark.
  expect_line_error("VERTEX_XY 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n", GraphFormat::kG2o, 2,
                    "which is a landmark");
}

TEST(GraphErrors, MixedDimensions) {
  expect_line_error("VERTEX_SE2 0 0 0 0\nVERTEX_SE3:QUAT 1 0 0 0 0 0 0 1\n", GraphFormat::kG2o, 2,
                    "line 1 (VERTEX_SE2) made the file 2-D");
  expect_line_error("EDGE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE3 1 2 1 0 0 0 0 0\n", GraphFormat::kIsam, 2, "mixed");
}

TEST(GraphErrors, ZeroQuaternion) {
  expect_line_error("VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0\n", GraphFormat::kG2o, 1, "quaternion");
}

TEST(GraphErrors, UnknownTagsAreCountedOrStrictErrors) {
  const std::string text = "VERTEX_SE2 0 0 0 0\nVERTEX_FOO 1\nVERTEX_FOO 2\nBAR\n";
  GraphReadReport report;
  const PoseGraph g = parse(text, GraphFormat::kG2o, &report);
  EXPECT_EQ(g.poses().size(), 1u);
  EXPECT_EQ(report.skipped_tags.at("VERTEX_FOO"), 2u);
  EXPECT_EQ(report.skipped_tags.at("BAR"), 1u);
  EXPECT_EQ(report.skipped_lines(), 3u);
  EXPECT_EQ(report.lines, 4u);
  ReadOptions strict;
  strict.skip_unknown_tags = false;
  EXPECT_FALSE(strict.check().has_value());
  expect_line_error(text, GraphFormat::kG2o, 2, "unknown tag 'VERTEX_FOO'", strict);
}

TEST(GraphErrors, IsamObservationOfAPoseNoEdgeReaches) {
  expect_line_error("EDGE2 0 1 1 0 0 1 0 0 1 0 1\nLANDMARK 7 0 1 1 1 0 1\n", GraphFormat::kIsam, 2, "pose 7");
}

}  // namespace
}  // namespace auvkit::posegraph
