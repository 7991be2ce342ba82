// The standard pose-graph benchmarks solved as slam-batch solves them (information check, chordal
// initialisation, Levenberg-Marquardt), scored by the SE-Sync objective F (docs/slam/objective.md).
// The bounds are the published figures the issue quotes, measured by others on the same files: SE-Sync's
// certified optima from below (no solution can have a lower F), the best of g2o, Ceres's examples and
// GTSAM from above. docs/slam/results.md has the whole table (scripts/bench_slam.sh).
#include <gtest/gtest.h>

#include "posegraph/graph_io.h"
#include "posegraph/information.h"
#include "posegraph/initialization.h"
#include "posegraph/objective.h"
#include "slam/solver.h"
#include "testing/testing.h"

namespace auvkit::slam {
namespace {

struct Solved {
  double f_file_guess = 0.0;
  double f_initialised = 0.0;
  double f_solution = 0.0;
  posegraph::InformationReport information;
  SolveReport report;
};

Solved solve(const std::filesystem::path& file, bool chordal = true) {
  Solved s;
  posegraph::PoseGraph g = posegraph::read_graph(file);
  s.information = posegraph::check_information(g);
  s.f_file_guess = posegraph::sesync_objective(g).total;
  if (chordal) posegraph::initialize(g);
  s.f_initialised = posegraph::sesync_objective(g).total;
  s.report = optimize(g);
  s.f_solution = posegraph::sesync_objective(g).total;
  return s;
}

// 3-D, isotropic noise: F is what the solver minimises (F = chi2 = 2 x Ceres cost), so the solution must be
// SE-Sync's certified optimum 24227.0 (the issue rounds it to 24230; GTSAM from chordal reaches 24231).
// From the file's odometry guess g2o ends at 57851, Ceres's pose_graph_3d example at 45112.
TEST(BenchmarkGraphs, Torus3DReachesTheCertifiedOptimum) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/torus3D.g2o");
  const Solved s = solve(file);
  EXPECT_NEAR(s.f_file_guess, 3772248.04, 0.01);  // notes: independent evaluation at the file's guess
  EXPECT_TRUE(s.report.converged) << s.report.termination;
  EXPECT_GT(s.f_solution, 24220.0);
  EXPECT_LT(s.f_solution, 24231.0);
  EXPECT_NEAR(s.f_solution, 2.0 * s.report.final_cost, 1e-6 * s.f_solution);
}

// parking-garage: optimum 1.263, GTSAM's Levenberg-Marquardt 1.2661. Its rotation information is not
// isotropic (2749 loop closures have a third rotation entry below 1), which is why chi2's minimiser stays
// 0.24 % above F's.
TEST(BenchmarkGraphs, ParkingGarageMatchesGtsam) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/parking-garage.g2o");
  const Solved s = solve(file);
  EXPECT_EQ(s.information.repaired + s.information.rejected, 0u);  // one edge at 4e-10 is valid
  EXPECT_GT(s.f_solution, 1.2625);
  EXPECT_LT(s.f_solution, 1.2662);
}

// 2-D, rotation weighted twice in F: Ceres 649.4 is the best published chi2 solver figure (optimum 638.6;
// g2o 2210, GTSAM from odometry 1.8e7). The file's odometry guess is F = 6.5e8.
TEST(BenchmarkGraphs, City10000MatchesTheBestPublishedSolver) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/city10000.g2o");
  const Solved s = solve(file);
  EXPECT_GT(s.f_solution, 638.5);
  EXPECT_LT(s.f_solution, 649.4);
  EXPECT_LT(s.f_initialised, 1000.0);  // chordal alone is already in the basin
}

// Anisotropic rotation noise: Ceres and GTSAM 1730, g2o 2130, optimum of F 1687.
TEST(BenchmarkGraphs, Sphere2500MatchesCeresAndGtsam) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/sphere2500.g2o");
  const Solved s = solve(file);
  EXPECT_GT(s.f_solution, 1687.0);
  EXPECT_LT(s.f_solution, 1730.1);
}

// 2-D, anisotropic with translation-rotation coupling: Ceres with corrected whitening 53.82.
TEST(BenchmarkGraphs, IntelMatchesCeresWithCorrectWhitening) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/intel.g2o");
  const Solved s = solve(file);
  EXPECT_LT(s.f_solution, 53.83);
  EXPECT_GT(s.f_solution, 50.0);
}

// MIT from its file guess: Levenberg-Marquardt stalls (F stays near 1e4 after 200 iterations); from the
// chordal start it converges to F = 64.3.
TEST(BenchmarkGraphs, MitNeedsTheChordalStart) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/MIT.g2o");
  const Solved chordal = solve(file, true);
  const Solved odometry = solve(file, false);
  EXPECT_LT(chordal.f_solution, 70.0);
  EXPECT_GT(odometry.f_solution, 10.0 * chordal.f_solution);
}

// cubicle.g2o: 5021 of its 16869 information matrices are indefinite (z-roll/z-pitch couplings far above
// the diagonal); decoupling repairs every one and the solve converges from the chordal start.
TEST(BenchmarkGraphs, CubicleIsRepairedAndSolved) {
  AUVKIT_REQUIRE_SHARED(file, "posegraph/se-sync/cubicle.g2o");
  const Solved s = solve(file);
  EXPECT_EQ(s.information.repaired, 5021u);
  EXPECT_EQ(s.information.rejected, 0u);
  EXPECT_TRUE(s.report.converged) << s.report.termination;
  EXPECT_LT(s.f_solution, 1e-3 * s.f_file_guess);
}

}  // namespace
}  // namespace auvkit::slam
