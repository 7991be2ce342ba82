// Batch pose-graph optimisation on Ceres (docs/slam/solver.md): every factor of a posegraph::PoseGraph
// as a whitened residual block, rotations on a manifold, robust losses per factor type, graduated
// non-convexity for loop closures, and per-pose marginal covariances with the gauge fixed.
//
// HEAVY (Ceres): no Ceres type appears in this header; lib/slam/factors.h (private) holds the residuals.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "posegraph/graph.h"
#include "posegraph/information.h"

namespace auvkit::slam {

// The kinds of factor a loss can be chosen for.
enum class FactorType {
  kOdometry,
  kLoopClosure,
  kPrior,
  kDepth,
  kRollPitch,
  kPosition,
  kPlanar,
  kCamera,
  kLandmark,
};
inline constexpr std::size_t kFactorTypeCount = 9;
std::string to_string(FactorType type);               // "odometry", "loop_closure", ...
FactorType parse_factor_type(std::string_view text);  // throws core::UsageError

// A robust loss on the whitened squared residual s = |U r|^2 (Ceres's convention: rho(s)).
struct RobustLoss {
  enum class Kind { kNone, kHuber, kCauchy, kSoftL1, kTukey } kind = Kind::kNone;
  // Where the loss turns from quadratic, in whitened residual units (sigmas); default 1.
  double scale = 1.0;
};
std::string to_string(const RobustLoss& loss);        // "none", "huber:1.5"
RobustLoss parse_robust_loss(std::string_view text);  // "cauchy:2", "none"; throws core::UsageError

// Graduated non-convexity with the truncated least squares loss (Yang et al., RA-L 2020) on loop
// closures: odometry and absolute factors are trusted; every loop closure gets a weight in [0, 1] that
// ends at 0 (outlier) or 1 (inlier).
struct GncOptions {
  bool enabled = false;
  // Inlier threshold on the whitened squared residual r^T Omega r: the chi-square quantile at this
  // probability with the factor's degrees of freedom (3 in 2-D, 6 in 3-D). Default 0.99.
  double inlier_probability = 0.99;
  double mu_step = 1.4;            // mu grows by this factor per outer iteration; default 1.4
  int max_outer_iterations = 100;  // default 100
  int inner_iterations = 20;       // Levenberg-Marquardt iterations per weighted solve; default 20
  // Relative cost change that ends a weighted solve; default 1e-6. The weights move after each one, so
  // converging it to the final solve's tolerance only spends time; the final solve uses the full one.
  double inner_function_tolerance = 1e-6;
  std::optional<std::string> check() const;
};

struct SolverOptions {
  enum class Minimizer { kLevenbergMarquardt, kDogleg } minimizer = Minimizer::kLevenbergMarquardt;
  enum class Linear { kSparseCholesky, kSparseSchur, kIterativeSchur } linear = Linear::kSparseCholesky;
  int max_iterations = 200;            // default 200
  double function_tolerance = 1e-10;   // relative cost change that stops the solve; default 1e-10
  double gradient_tolerance = 1e-12;   // default 1e-12
  double parameter_tolerance = 1e-10;  // default 1e-10
  int threads = 1;                     // default 1 (the benchmarks are single-core)
  // Losses per factor type (indexed by FactorType); default none everywhere.
  std::array<RobustLoss, kFactorTypeCount> losses{};
  GncOptions gnc;
  // Marginal covariances of every pose (and landmark) after the solve; default off (costly).
  bool covariances = false;
  bool verbose = false;  // Ceres's per-iteration log on stderr
  std::optional<std::string> check() const;
};

struct PoseCovariance {
  posegraph::Key id = 0;
  // 3-D: 6x6 in (x, y, z, rx, ry, rz): position in the world frame, rotation as a rotation vector in the
  // body frame (T = T_est * Exp(delta)), the tangent order of the information matrices (graph.h).
  // 2-D: 3x3 in (x, y, theta).
  Eigen::MatrixXd covariance;
};

struct LandmarkCovariance {
  posegraph::Key id = 0;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // world frame (2-D: z row/col zero)
};

struct SolveReport {
  bool converged = false;
  std::string termination;  // Ceres's message
  int iterations = 0;
  double initial_cost = 0.0;  // Ceres cost: 1/2 sum |U r|^2 (after losses)
  double final_cost = 0.0;
  double seconds = 0.0;  // wall time of the solve(s), without initialisation
  std::size_t residual_blocks = 0;
  std::size_t parameter_blocks = 0;
  // The gauge: the poses held fixed (the graph's fixed poses, or the first pose when nothing else fixes it).
  std::vector<posegraph::Key> anchored;
  // GNC: loop closures (indices into graph.edges) with weight 0 at the end.
  std::vector<std::size_t> rejected_loop_closures;
  int gnc_outer_iterations = 0;
  std::vector<PoseCovariance> pose_covariances;          // when SolverOptions::covariances
  std::vector<LandmarkCovariance> landmark_covariances;  // when SolverOptions::covariances
};

// Optimises the graph's poses and landmarks in place, from their current values (initialise them first:
// posegraph::initialize). Throws core::InputError naming the factor when one refers to a missing vertex,
// or naming the poses that no factor ties to the gauge ("pose 17 is unconstrained: no factor connects it
// to the anchored poses"); core::UsageError for bad options. Information matrices must be positive
// definite (posegraph::check_information); a factor whose information is not is named in the error.
SolveReport optimize(posegraph::PoseGraph& graph, const SolverOptions& options = {});

// The poses that no chain of factors connects to the gauge (fixed poses, priors, absolute positions).
// Empty when the graph is fully constrained.
std::vector<posegraph::Key> unconstrained_poses(const posegraph::PoseGraph& graph);

}  // namespace auvkit::slam
