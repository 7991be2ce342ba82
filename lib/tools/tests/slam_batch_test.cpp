// slam-batch end to end, run as a user runs it, on the shared benchmark graphs and on small graphs the
// tests write. Expected values never come from slam-batch's own code paths:
// - SE-Sync's certified optimum and GTSAM's published objective on parking-garage (issue 7), F at the
//   file's own guess computed by an independent script (the method of docs/slam/objective.md);
// - the files' own contents (vertex and edge counts, EQUIV lines, the same graph shipped as TORO and g2o);
// - lib/posegraph's readers reading back what the tool wrote, and `slam-batch evaluate` scoring those
//   poses against the original file's edges;
// - graphs built here whose answer is known by construction (a disconnected graph, an indefinite
//   information matrix, bogus loop closures appended to a real graph).
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "posegraph/graph_io.h"
#include "posegraph/trajectory_io.h"
#include "testing/testing.h"

namespace auvkit::tools {
namespace {

using testing::run_command;
using testing::shell_quote;

std::string tool() { return shell_quote(testing::tool_path("slam-batch")); }
std::string q(const std::filesystem::path& p) { return shell_quote(p.string()); }

// The summary of a command run with --json (on standard output when the graph goes to a file).
nlohmann::json run_json(const std::string& command) {
  auto r = run_command(command);
  EXPECT_EQ(r.exit_code, 0) << command << "\n" << r.err;
  if (r.exit_code != 0) return {};
  return nlohmann::json::parse(r.out);
}

// `slam-batch evaluate GRAPH --solution SOLVED`: SE-Sync F printed as text ("sesync_F <value>", ten
// significant digits). The text form is read because evaluate --json prints its summary on standard
// error (docs/tools/slam-batch.md, "Known problems").
double evaluate_f(const std::filesystem::path& graph, const std::filesystem::path& solution) {
  auto r = run_command(tool() + " evaluate " + q(graph) + " --solution " + q(solution));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(r.out);
  std::string key;
  double value = NAN;
  while (in >> key) {
    if (key == "sesync_F") {
      in >> value;
      break;
    }
  }
  EXPECT_TRUE(std::isfinite(value)) << r.out;
  return value;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write_text(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
}

std::vector<std::string> lines_of(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);)
    if (!line.empty()) lines.push_back(line);
  return lines;
}

size_t count_tag(const std::filesystem::path& path, const std::string& tag) {
  size_t n = 0;
  for (const auto& line : lines_of(path))
    if (line.rfind(tag + " ", 0) == 0) ++n;
  return n;
}

bool contains(const std::string& haystack, const std::string& needle) {
  return haystack.find(needle) != std::string::npos;
}

// ------------------------------------------------------------------ parking garage: the optimum

// On the garage the solve ends between SE-Sync's certified optimum (nothing can go below 1.263) and
// GTSAM's published 1.2661; the solved graph reads back whole and scores the same F when evaluated on the
// original file's edges.
TEST(SlamBatchSolve, ParkingGarageEndsBetweenTheOptimumAndGtsam) {
  AUVKIT_REQUIRE_SHARED(garage, "posegraph/se-sync/parking-garage.g2o");
  testing::TempDir dir;
  const auto solved = dir / "garage-solved.g2o";
  const auto s = run_json(tool() + " solve " + q(garage) + " -o " + q(solved) + " --json");
  ASSERT_FALSE(s.is_null());
  // Counts of the file itself (awk over the first token: 1661 VERTEX_SE3:QUAT, 6275 EDGE_SE3:QUAT).
  EXPECT_EQ(s["poses"], 1661);
  EXPECT_EQ(s["edges"], 6275);
  EXPECT_EQ(s["dimension"], 3);
  EXPECT_EQ(s["format"], "g2o");
  EXPECT_TRUE(s["converged"].get<bool>()) << s["termination"];
  // F at the file's guess: 16,723.84 by the independent script of the notes (section 4).
  EXPECT_NEAR(s["objective"]["file_guess"]["sesync_F"].get<double>(), 16723.84, 0.01);
  // SE-Sync's certified optimum is 1.263 (1.2625 allows its rounding); GTSAM's published figure 1.2661.
  const double f = s["objective"]["solution"]["sesync_F"].get<double>();
  EXPECT_GE(f, 1.2625);
  EXPECT_LE(f, 1.2662);

  const posegraph::PoseGraph back = posegraph::read_graph(solved);
  EXPECT_EQ(back.poses().size(), 1661u);
  EXPECT_EQ(back.edges.size(), 6275u);
  // The written poses, scored on the original file's edges, give the summary's F (the g2o writer keeps
  // 17 digits; the text of evaluate has 10).
  EXPECT_NEAR(evaluate_f(garage, solved), f, 1e-8 * f + 1e-9);
}

// ------------------------------------------------------------------ initialisation

// MIT from the composed odometry stalls in a local minimum (F around 1e4); the chordal relaxation starts
// in the global basin (F around 64). That difference is the reason --init chordal is the default.
TEST(SlamBatchSolve, ChordalInitialisationBeatsOdometryOnMit) {
  AUVKIT_REQUIRE_SHARED(mit, "posegraph/se-sync/MIT.g2o");
  testing::TempDir dir;
  const auto odometry =
      run_json(tool() + " solve " + q(mit) + " --init odometry -o " + q(dir / "odo.g2o") + " --json");
  const auto chordal =
      run_json(tool() + " solve " + q(mit) + " --init chordal -o " + q(dir / "chordal.g2o") + " --json");
  ASSERT_FALSE(odometry.is_null());
  ASSERT_FALSE(chordal.is_null());
  EXPECT_EQ(chordal["poses"], 808);
  EXPECT_EQ(chordal["edges"], 827);
  EXPECT_EQ(odometry["init"], "odometry");
  EXPECT_EQ(chordal["init"], "chordal");
  const double f_odometry = odometry["objective"]["solution"]["sesync_F"].get<double>();
  const double f_chordal = chordal["objective"]["solution"]["sesync_F"].get<double>();
  EXPECT_LT(f_chordal, 100.0);
  EXPECT_GT(f_odometry, 1000.0);
  EXPECT_LT(10 * f_chordal, f_odometry);
}

// ------------------------------------------------------------------ trajectory outputs

void expect_same_pose(const geo::Pose3& a, const geo::Pose3& b, double tolerance, const std::string& what) {
  EXPECT_LT((a.p_m - b.p_m).norm(), tolerance) << what;
  EXPECT_LT(a.q.angularDistance(b.q), tolerance) << what;
}

// TUM and KITTI files have one line per pose, read back with the library's readers, and hold the solved
// graph's poses in order; the first is the anchored (unmoved) first vertex, which for smallGrid3D is the
// file's identity vertex 0.
TEST(SlamBatchSolve, TumAndKittiHoldTheSolvedPoses) {
  AUVKIT_REQUIRE_SHARED(grid, "posegraph/se-sync/smallGrid3D.g2o");
  testing::TempDir dir;
  const auto solved = dir / "solved.g2o", tum = dir / "traj.tum", kitti = dir / "traj.kitti";
  const auto s = run_json(tool() + " solve " + q(grid) + " -o " + q(solved) + " --tum " + q(tum) +
                          " --kitti " + q(kitti) + " --json");
  ASSERT_FALSE(s.is_null());
  const posegraph::PoseGraph file = posegraph::read_graph(grid);
  const posegraph::PoseGraph back = posegraph::read_graph(solved);
  ASSERT_EQ(back.poses().size(), 125u);  // 125 VERTEX_SE3:QUAT lines in the file

  EXPECT_EQ(lines_of(tum).size(), 125u);
  EXPECT_EQ(lines_of(kitti).size(), 125u);
  const auto tum_poses = posegraph::read_tum(tum);
  const auto kitti_poses = posegraph::read_kitti(kitti);
  ASSERT_EQ(tum_poses.size(), 125u);
  ASSERT_EQ(kitti_poses.size(), 125u);
  for (size_t i = 0; i < 125; ++i) {
    const auto& v = back.poses()[i];
    // No times in a g2o file: the TUM stamp is the vertex id.
    EXPECT_EQ(tum_poses[i].first, static_cast<double>(v.id));
    expect_same_pose(tum_poses[i].second, v.T_world_body, 1e-6, "TUM pose " + std::to_string(i));
    // KITTI prints fewer digits and re-orthonormalises the rotation.
    expect_same_pose(kitti_poses[i].second, v.T_world_body, 1e-5, "KITTI pose " + std::to_string(i));
  }
  // The gauge: the first vertex does not move, so the first line is the file's own vertex 0.
  expect_same_pose(tum_poses.front().second, file.poses().front().T_world_body, 1e-9, "anchor (TUM)");
  expect_same_pose(kitti_poses.front().second, file.poses().front().T_world_body, 1e-6, "anchor (KITTI)");
  // ...and the solve did move the others (the file's guess has F = 120,559.80, notes section 4).
  EXPECT_GT((back.poses().back().T_world_body.p_m - file.poses().back().T_world_body.p_m).norm(), 1e-3);
}

// ------------------------------------------------------------------ covariances

struct Covariances {
  std::vector<int64_t> ids;
  std::vector<Eigen::MatrixXd> matrices;
};

Covariances read_covariances(const std::filesystem::path& path) {
  Covariances c;
  for (const auto& line : lines_of(path)) {
    const auto j = nlohmann::json::parse(line);
    const int n = j["dimension"];
    const auto values = j["covariance"].get<std::vector<double>>();
    EXPECT_EQ(values.size(), static_cast<size_t>(n * n)) << line;
    if (values.size() != static_cast<size_t>(n * n)) continue;
    Eigen::MatrixXd m(n, n);
    for (int r = 0; r < n; ++r)
      for (int k = 0; k < n; ++k) m(r, k) = values[r * n + k];
    c.ids.push_back(j["id"]);
    c.matrices.push_back(m);
  }
  return c;
}

// One JSON line per pose, in pose order; each covariance symmetric positive semi-definite of the graph's
// tangent size; the anchored first pose has exactly zero covariance (the gauge), every other pose a
// positive variance on every axis.
void expect_pose_covariances(const std::filesystem::path& graph_file, int dimension) {
  testing::TempDir dir;
  const auto cov = dir / "cov.jsonl";
  const auto s = run_json(tool() + " solve " + q(graph_file) + " -o " + q(dir / "solved.g2o") +
                          " --covariances " + q(cov) + " --json");
  ASSERT_FALSE(s.is_null());
  const posegraph::PoseGraph file = posegraph::read_graph(graph_file);
  const Covariances c = read_covariances(cov);
  ASSERT_EQ(c.ids.size(), file.poses().size());
  for (size_t i = 0; i < c.ids.size(); ++i) {
    const Eigen::MatrixXd& m = c.matrices[i];
    EXPECT_EQ(c.ids[i], file.poses()[i].id);
    ASSERT_EQ(m.rows(), dimension);
    const double scale = m.cwiseAbs().maxCoeff();
    EXPECT_LE((m - m.transpose()).cwiseAbs().maxCoeff(), 1e-9 * scale + 1e-300) << "pose " << c.ids[i];
    if (i == 0) {
      EXPECT_EQ(scale, 0.0) << "the anchor's covariance must be zero:\n" << m;
      continue;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(0.5 * (m + m.transpose()));
    EXPECT_GE(eig.eigenvalues().minCoeff(), -1e-9 * scale) << "pose " << c.ids[i] << "\n" << m;
    EXPECT_GT(m.diagonal().minCoeff(), 0.0) << "pose " << c.ids[i] << "\n" << m;
  }
  // Uncertainty grows away from the anchor along the chain: the last pose is less certain in position
  // than the second.
  EXPECT_GT(c.matrices.back().topLeftCorner(2, 2).trace(), c.matrices[1].topLeftCorner(2, 2).trace());
}

TEST(SlamBatchSolve, CovariancesAreSymmetricPsdAndZeroAtTheAnchor3d) {
  AUVKIT_REQUIRE_SHARED(grid, "posegraph/se-sync/smallGrid3D.g2o");
  expect_pose_covariances(grid, 6);
}

TEST(SlamBatchSolve, CovariancesAreSymmetricPsdAndZeroAtTheAnchor2d) {
  AUVKIT_REQUIRE_SHARED(w100, "posegraph/gtsam/w100.graph");
  expect_pose_covariances(w100, 3);
}

// ------------------------------------------------------------------ outlier rejection

// Wrong loop closures appended to intel.g2o (1728 poses, 2512 edges), each with the information of the
// file's first loop closure (17->270: 118.665 1.6642 0.92189 152.151 47.0993 144.764), so that only their
// inconsistency gives them away.
constexpr int kBogus = 10;
constexpr const char* kLoopInformation = " 118.665 1.6642 0.92189 152.151 47.0993 144.764\n";

std::filesystem::path append_edges(const std::filesystem::path& intel, const std::string& extra,
                                   const std::filesystem::path& path) {
  std::string text = read_text(intel);
  if (!text.empty() && text.back() != '\n') text += '\n';
  write_text(path, text + extra);
  return path;
}

// Random pairs of poses at least 300 ids apart with a random relative pose (up to 10 m each way, any
// heading): the outliers of the brief. Seed 7 was the first one tried.
std::filesystem::path write_random_outliers(const std::filesystem::path& intel, const testing::TempDir& dir) {
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> pose(0, 1727);
  std::uniform_real_distribution<double> offset(-10.0, 10.0), angle(-M_PI, M_PI);
  std::ostringstream extra;
  extra.precision(10);
  for (int k = 0; k < kBogus;) {
    const int a = pose(rng), b = pose(rng);
    if (std::abs(a - b) < 300) continue;
    extra << "EDGE_SE2 " << a << " " << b << " " << offset(rng) << " " << offset(rng) << " " << angle(rng)
          << kLoopInformation;
    ++k;
  }
  return append_edges(intel, extra.str(), dir / "intel-random-outliers.g2o");
}

// Wrong copies of genuine loop closures: every 78th loop closure of the file (|from - to| > 1) again,
// its translation moved by 5 to 10 m and its heading turned by 0.5 to 1 rad. Each contradicts a genuine
// closure between the same two poses, so a consistency check must find it by construction.
std::filesystem::path write_wrong_copies(const std::filesystem::path& intel, const testing::TempDir& dir) {
  std::vector<std::vector<std::string>> loops;
  std::istringstream in(read_text(intel));
  for (std::string line; std::getline(in, line);) {
    std::istringstream fields(line);
    std::vector<std::string> f;
    for (std::string w; fields >> w;) f.push_back(w);
    if (f.size() == 12 && f[0] == "EDGE_SE2" && std::abs(std::stol(f[1]) - std::stol(f[2])) > 1)
      loops.push_back(f);
  }
  EXPECT_EQ(loops.size(), 785u);  // awk: EDGE_SE2 lines with |i - j| > 1
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> length(5.0, 10.0), direction(-M_PI, M_PI), turn(0.5, 1.0);
  std::ostringstream extra;
  extra.precision(10);
  for (int k = 0; k < kBogus; ++k) {
    const auto& f = loops.at(static_cast<size_t>(k) * 78);
    const double l = length(rng), d = direction(rng), t = (k % 2 ? -1 : 1) * turn(rng);
    extra << "EDGE_SE2 " << f[1] << " " << f[2] << " " << std::stod(f[3]) + l * std::cos(d) << " "
          << std::stod(f[4]) + l * std::sin(d) << " " << std::stod(f[5]) + t << kLoopInformation;
  }
  return append_edges(intel, extra.str(), dir / "intel-wrong-copies.g2o");
}

struct OutlierRun {
  nlohmann::json summary;
  double genuine_f = NAN;  // F of the solved poses over the original file's edges
};

OutlierRun solve_with(const std::filesystem::path& input, const std::filesystem::path& original,
                      const testing::TempDir& dir, const std::string& name, const std::string& options) {
  OutlierRun run;
  const auto solved = dir / (name + ".g2o");
  run.summary = run_json(tool() + " solve " + q(input) + " " + options + " -o " + q(solved) + " --json -q");
  if (!run.summary.is_null()) run.genuine_f = evaluate_f(original, solved);
  return run;
}

// The clean solve, the yardstick of the outlier tests: 53.82 on intel is the figure for Ceres
// with corrected whitening.
double clean_intel_f(const std::filesystem::path& intel, const testing::TempDir& dir) {
  const auto clean = solve_with(intel, intel, dir, "clean", "");
  EXPECT_NEAR(clean.genuine_f, 53.82, 0.01);
  return clean.genuine_f;
}

// Wrong copies of genuine closures: PCM drops them before the solve, GNC (from the file's guess or the
// default chordal start, and after PCM) gives them weight 0; the solved poses then score on the genuine
// edges as the clean solve does.
TEST(SlamBatchOutliers, PcmAndGncRejectWrongCopiesOfLoopClosures) {
  AUVKIT_REQUIRE_SHARED(intel, "posegraph/se-sync/intel.g2o");
  testing::TempDir dir;
  const auto dirty = write_wrong_copies(intel, dir);
  const double clean = clean_intel_f(intel, dir);
  const auto none = solve_with(dirty, intel, dir, "none", "--max-iterations 50");
  const auto pcm = solve_with(dirty, intel, dir, "pcm", "--outliers pcm");
  const auto gnc = solve_with(dirty, intel, dir, "gnc", "--outliers gnc --init none");
  const auto gnc_chordal = solve_with(dirty, intel, dir, "gnc-chordal", "--outliers gnc");
  const auto both = solve_with(dirty, intel, dir, "both", "--outliers pcm+gnc");
  ASSERT_FALSE(none.summary.is_null() || pcm.summary.is_null() || gnc.summary.is_null() ||
               gnc_chordal.summary.is_null() || both.summary.is_null());
  EXPECT_EQ(none.summary["edges"], 2512 + kBogus);  // 2512 EDGE_SE2 lines in the file
  // The control: left in, the wrong closures distort the map (else this test could not fail).
  EXPECT_GT(none.genuine_f, 2 * clean);
  EXPECT_GE(pcm.summary["pcm_rejected"].get<int>(), kBogus - 2);
  EXPECT_LE(pcm.summary["pcm_rejected"].get<int>(), kBogus + 2);
  EXPECT_GE(gnc.summary["gnc_rejected"].get<int>(), kBogus - 2);
  EXPECT_LE(gnc.summary["gnc_rejected"].get<int>(), kBogus + 2);
  EXPECT_LT(pcm.genuine_f, 1.03 * clean);
  EXPECT_GE(gnc_chordal.summary["gnc_rejected"].get<int>(), kBogus - 2);
  EXPECT_LE(gnc_chordal.summary["gnc_rejected"].get<int>(), kBogus + 2);
  EXPECT_LT(gnc.genuine_f, 1.03 * clean);
  EXPECT_LT(gnc_chordal.genuine_f, 1.03 * clean);
  EXPECT_LT(both.genuine_f, 1.03 * clean);
}

// Random closures between poses far apart in the chain (the brief's outliers). GNC from the file's guess
// rejects them all. PCM rejects 9 of the 10: 1173->1501 joins two stretches of the corridor that no
// genuine closure ties together, so the drift of the odometry between them makes it consistent with
// every other closure, and the map bends to absorb it (its own whitened residual ends at 3, under the
// gate of 11.3). PCM must still remove most of the damage.
TEST(SlamBatchOutliers, RandomFarApartClosures) {
  AUVKIT_REQUIRE_SHARED(intel, "posegraph/se-sync/intel.g2o");
  testing::TempDir dir;
  const auto dirty = write_random_outliers(intel, dir);
  const double clean = clean_intel_f(intel, dir);
  const auto none = solve_with(dirty, intel, dir, "none", "--max-iterations 50");
  const auto pcm = solve_with(dirty, intel, dir, "pcm", "--outliers pcm");
  const auto gnc = solve_with(dirty, intel, dir, "gnc", "--outliers gnc --init none");
  ASSERT_FALSE(none.summary.is_null() || pcm.summary.is_null() || gnc.summary.is_null());
  EXPECT_GT(none.genuine_f, 10 * clean);
  EXPECT_GE(pcm.summary["pcm_rejected"].get<int>(), kBogus - 2);
  EXPECT_LT(pcm.genuine_f, 0.1 * none.genuine_f);
  EXPECT_GE(gnc.summary["gnc_rejected"].get<int>(), kBogus - 2);
  EXPECT_LE(gnc.summary["gnc_rejected"].get<int>(), kBogus + 2);
  EXPECT_LT(gnc.genuine_f, 1.03 * clean);
}

// GNC with the default chordal initialisation, on ten random closures (made by a Python script with the
// same recipe; kept literally so the case is reproducible). A relaxation over every edge, the bogus ones
// included, once led GNC to reject 22 closures and end at F = 9383 on the genuine edges (clean 53.82), so
// --outliers gnc initialises from the odometry edges alone.
TEST(SlamBatchOutliers, GncAfterChordalRejectsRandomClosures) {
  AUVKIT_REQUIRE_SHARED(intel, "posegraph/se-sync/intel.g2o");
  testing::TempDir dir;
  const std::string extra =
      "EDGE_SE2 663 308 -2.103530 -9.034272 2.017603 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 192 748 1.655760 8.194081 -1.791695 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 176 888 -1.636557 -5.186740 0.320577 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 121 1693 1.309074 8.948994 0.820331 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 1193 126 1.542059 -2.066391 2.990882 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 95 1140 7.169369 -4.207814 -2.234078 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 241 1169 -3.830364 6.322527 -2.005038 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 1308 384 -2.552049 0.954889 -2.745685 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 122 1267 -5.880826 3.607999 -0.454720 118.665 1.6642 0.92189 152.151 47.0993 144.764\n"
      "EDGE_SE2 643 953 1.711237 -0.936312 -1.257463 118.665 1.6642 0.92189 152.151 47.0993 144.764\n";
  const auto dirty = append_edges(intel, extra, dir / "intel-chordal-gnc.g2o");
  const double clean = clean_intel_f(intel, dir);
  const auto gnc = solve_with(dirty, intel, dir, "gnc", "--outliers gnc");
  ASSERT_FALSE(gnc.summary.is_null());
  EXPECT_GE(gnc.summary["gnc_rejected"].get<int>(), kBogus - 2);
  EXPECT_LE(gnc.summary["gnc_rejected"].get<int>(), kBogus + 2);
  EXPECT_LT(gnc.genuine_f, 1.03 * clean);
}

// ------------------------------------------------------------------ convert

// csail.toro and csail.g2o are the same graph shipped in both formats (riSAM): the TORO file converted
// to g2o reads back with the g2o file's vertices, edges and information matrices.
TEST(SlamBatchConvert, CsailToroBecomesTheShippedG2o) {
  AUVKIT_REQUIRE_SHARED(toro, "posegraph/risam/csail.toro");
  AUVKIT_REQUIRE_SHARED(g2o, "posegraph/risam/csail.g2o");
  testing::TempDir dir;
  const auto out = dir / "csail.g2o";
  const auto s = run_json(tool() + " convert " + q(toro) + " -o " + q(out) + " --json");
  ASSERT_FALSE(s.is_null());
  EXPECT_EQ(s["format"], "toro");
  EXPECT_EQ(s["output_format"], "g2o");
  EXPECT_EQ(count_tag(out, "VERTEX_SE2"), 1045u);  // 1045 VERTEX2 lines in the TORO file
  EXPECT_EQ(count_tag(out, "EDGE_SE2"), 1172u);    // 1172 EDGE2 lines

  const posegraph::PoseGraph converted = posegraph::read_graph(out);
  const posegraph::PoseGraph shipped = posegraph::read_graph(g2o);
  ASSERT_EQ(converted.poses().size(), shipped.poses().size());
  ASSERT_EQ(converted.edges.size(), shipped.edges.size());
  auto near = [](double a, double b) { return std::abs(a - b) <= 1e-9 * std::max(1.0, std::abs(b)); };
  size_t bad = 0;
  for (size_t i = 0; i < shipped.poses().size(); ++i) {
    const auto& a = converted.poses()[i];
    const auto& b = shipped.poses()[i];
    if (a.id != b.id || !near(a.T_world_body.p_m.x(), b.T_world_body.p_m.x()) ||
        !near(a.T_world_body.p_m.y(), b.T_world_body.p_m.y()) ||
        !near(posegraph::yaw_of(a.T_world_body.q), posegraph::yaw_of(b.T_world_body.q)))
      ++bad;
  }
  EXPECT_EQ(bad, 0u) << "vertices differ";
  bad = 0;
  for (size_t i = 0; i < shipped.edges.size(); ++i) {
    const auto& a = converted.edges[i];
    const auto& b = shipped.edges[i];
    bool same = a.from == b.from && a.to == b.to && near(a.T_from_to.p_m.x(), b.T_from_to.p_m.x()) &&
                near(a.T_from_to.p_m.y(), b.T_from_to.p_m.y()) &&
                near(posegraph::yaw_of(a.T_from_to.q), posegraph::yaw_of(b.T_from_to.q)) &&
                a.information.rows() == 3 && b.information.rows() == 3;
    for (int r = 0; same && r < 3; ++r)
      for (int k = 0; same && k < 3; ++k) same = near(a.information(r, k), b.information(r, k));
    if (!same) {
      if (bad < 3) ADD_FAILURE() << "edge " << i << " (" << b.from << "->" << b.to << ") differs";
      ++bad;
    }
  }
  EXPECT_EQ(bad, 0u);
}

// w100.graph's 40 EQUIV lines (TORO's "the same pose") survive a TORO -> TORO rewrite as EQUIV lines,
// with the file's 100 VERTEX2 and 300 EDGE2.
TEST(SlamBatchConvert, W100KeepsItsEquivLines) {
  AUVKIT_REQUIRE_SHARED(w100, "posegraph/gtsam/w100.graph");
  ASSERT_EQ(count_tag(w100, "EQUIV"), 40u);
  testing::TempDir dir;
  const auto out = dir / "w100.toro";
  auto r = run_command(tool() + " convert " + q(w100) + " -o " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(count_tag(out, "EQUIV"), 40u);
  EXPECT_EQ(count_tag(out, "EDGE2"), count_tag(w100, "EDGE2"));
  EXPECT_EQ(count_tag(out, "VERTEX2"), count_tag(w100, "VERTEX2"));
}

// ------------------------------------------------------------------ information matrices

// Three 3-D poses; edge 1->2 (line 5) carries cubicle.g2o's indefinite pattern (its edge 1->2: a
// z-roll-pitch block [[10, 84022.3, 132748], [84022.3, 10, 0], [132748, 0, 10]]).
std::filesystem::path write_indefinite_graph(const testing::TempDir& dir) {
  const auto path = dir / "indefinite.g2o";
  write_text(path,
             "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n"
             "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n"
             "VERTEX_SE3:QUAT 2 2 0 0 0 0 0 1\n"
             "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 100 0 0 0 0 0 100 0 0 0 0 100 0 0 0 400 0 0 400 0 400\n"
             "EDGE_SE3:QUAT 1 2 1 0 0 0 0 0 1 2.46483e+06 5.3553e+06 0 0 0 0 1.52034e+07 0 0 0 0 10 "
             "84022.3 132748 0 10 0 0 10 0 91520.2\n");
  return path;
}

TEST(SlamBatchInformation, FailNamesTheIndefiniteEdgeAndItsLine) {
  testing::TempDir dir;
  const auto graph = write_indefinite_graph(dir);
  auto r = run_command(tool() + " solve " + q(graph) + " --information fail -o " + q(dir / "out.g2o"));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "edge 1->2")) << r.err;
  EXPECT_TRUE(contains(r.err, graph.string())) << r.err;
  EXPECT_TRUE(contains(r.err, "line 5")) << r.err;
}

TEST(SlamBatchInformation, DecoupleByDefaultSolvesAndWarnsNamingTheEdge) {
  testing::TempDir dir;
  const auto graph = write_indefinite_graph(dir);
  auto r = run_command(tool() + " solve " + q(graph) + " -o " + q(dir / "out.g2o") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(contains(r.err, "warning")) << r.err;
  EXPECT_TRUE(contains(r.err, "edge 1->2")) << r.err;
  EXPECT_TRUE(contains(r.err, graph.string() + ":5")) << r.err;
  const auto s = nlohmann::json::parse(r.out);
  EXPECT_EQ(s["information_repaired"], 1);
  EXPECT_EQ(s["information_rejected"], 0);
  EXPECT_TRUE(s["converged"].get<bool>());
  // Both measurements agree with the guess (1 m steps along x), so the solution stays there: F = 0.
  EXPECT_LT(s["objective"]["solution"]["sesync_F"].get<double>(), 1e-12);
}

// ------------------------------------------------------------------ errors

TEST(SlamBatchErrors, MissingFileIsExit3NamingIt) {
  testing::TempDir dir;
  const auto missing = dir / "no-such-graph.g2o";
  auto r = run_command(tool() + " solve " + q(missing) + " -o " + q(dir / "out.g2o"));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, missing.string())) << r.err;
}

TEST(SlamBatchErrors, MalformedLineIsExit3NamingTheLine) {
  testing::TempDir dir;
  const auto graph = dir / "bad.g2o";
  write_text(graph,
             "VERTEX_SE2 0 0 0 0\n"
             "VERTEX_SE2 1 1 0 0\n"
             "EDGE_SE2 0 1 1 zero 0 1 0 0 1 0 1\n");
  auto r = run_command(tool() + " solve " + q(graph) + " -o " + q(dir / "out.g2o"));
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_TRUE(contains(r.err, "line 3")) << r.err;
  EXPECT_TRUE(contains(r.err, graph.string())) << r.err;
}

// Poses 2 and 3 are tied to each other but to nothing that reaches the anchored pose 0.
TEST(SlamBatchErrors, DisconnectedGraphIsExit3NamingTheUnconstrainedPoses) {
  testing::TempDir dir;
  const auto graph = dir / "split.g2o";
  write_text(graph,
             "VERTEX_SE2 0 0 0 0\n"
             "VERTEX_SE2 1 1 0 0\n"
             "VERTEX_SE2 2 5 0 0\n"
             "VERTEX_SE2 3 6 0 0\n"
             "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n"
             "EDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n");
  for (const char* init : {"chordal", "none"}) {
    auto r = run_command(tool() + " solve " + q(graph) + " --init " + init + " -o " + q(dir / "out.g2o"));
    EXPECT_EQ(r.exit_code, 3) << "--init " << init << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, "unconstrained")) << "--init " << init << "\n" << r.err;
    EXPECT_TRUE(contains(r.err, "2, 3")) << "--init " << init << "\n" << r.err;
  }
}

TEST(SlamBatchErrors, BadOptionsAreExit2) {
  AUVKIT_REQUIRE_SHARED(tiny, "posegraph/se-sync/tinyGrid3D.g2o");
  testing::TempDir dir;
  auto r = run_command(tool() + " solve " + q(tiny) + " --loss wheel=huber -o " + q(dir / "out.g2o"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "wheel")) << r.err;
  r = run_command(tool() + " solve " + q(tiny) + " --loss loop_closure=springy -o " + q(dir / "out.g2o"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "springy")) << r.err;
  r = run_command(tool() + " solve " + q(tiny) + " -o " + q(dir / "out.xyz"));
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_TRUE(contains(r.err, "out.xyz")) << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "out.xyz"));
  // A valid loss is accepted (so the two refusals above are about the values, not the flag).
  r = run_command(tool() + " solve " + q(tiny) + " --loss loop_closure=cauchy:2 -o " + q(dir / "out.g2o"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// ------------------------------------------------------------------ docs

TEST(SlamBatchCli, EveryOptionIsDocumented) {
  const std::string doc = read_text(testing::source_dir() / "docs/tools/slam-batch.md");
  ASSERT_FALSE(doc.empty());
  for (const char* command : {"solve", "evaluate", "convert", "mission"}) {
    auto r = run_command(tool() + " " + command + " --help-json");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    const auto options = nlohmann::json::parse(r.out)["options"];
    EXPECT_FALSE(options.empty()) << command;
    for (const auto& o : options) {
      const std::string flag = o.value("flag", "");
      const std::string key = o["key"];
      EXPECT_TRUE((!flag.empty() && contains(doc, "`" + flag)) || contains(doc, "`" + key + "`"))
          << "slam-batch " << command << " option " << key << " is not in docs/tools/slam-batch.md";
    }
  }
}

}  // namespace
}  // namespace auvkit::tools
