// Loop-closure outlier rejection by pairwise consistency maximisation (PCM; Mangelson, Dominic, Eustice and
// Vasudevan, "Pairwise Consistent Measurement Set Maximization for Robust Multi-robot Map Merging",
// ICRA 2018). docs/slam/outliers.md.
//
// Odometry (EdgeKind::kOdometry) is trusted; every other relative-pose edge is a candidate. Two candidates
// a: i->k and b: j->l are consistent when the cycle
//     z_a^-1 * odo(i->j) * z_b * odo(l->k)
// is the identity within its first-order covariance: the squared Mahalanobis distance of its logarithm
// is at most the chi-square quantile with 3 (2-D) or 6 (3-D) degrees of freedom. The largest set of
// mutually consistent candidates (the maximum clique of the consistency graph) is accepted.
//
// The odometry chain follows the poses sorted by id: consecutive ids joined by a kOdometry edge (either
// direction) are one chain; a missing link starts a new chain. Candidates with an endpoint on no chain of
// two or more poses cannot be tested and are accepted (PcmReport::untestable). A pair whose cycle would
// need odometry between two different chains is not tested and counts as consistent (no evidence against).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "geo/pose.h"
#include "posegraph/graph.h"
#include "posegraph/max_clique.h"

namespace auvkit::posegraph {

using Matrix6d = Eigen::Matrix<double, 6, 6>;
using Vector6d = Eigen::Matrix<double, 6, 1>;

struct PcmOptions {
  // Chi-square probability of the consistency gate: a pair is consistent when its squared Mahalanobis
  // distance is below the quantile of chi-square(3 in 2-D, 6 in 3-D) at this probability. In (0, 1);
  // default 0.99 (gate 11.34 in 2-D, 16.81 in 3-D).
  double probability = 0.99;
  // Overrides the gate by a squared Mahalanobis distance (dimensionless) when set; must be > 0.
  // Default unset.
  std::optional<double> threshold;
  // The maximum-clique search (exact with a work limit by default).
  MaxCliqueOptions clique;

  // nullopt when valid, else e.g. "pcm.probability = 1.5, must be in (0, 1)".
  std::optional<std::string> check() const;
};

struct PcmReport {
  std::vector<std::size_t> accepted;    // candidate indices into graph.edges, ascending (includes untestable)
  std::vector<std::size_t> rejected;    // candidate indices into graph.edges, ascending
  std::vector<std::size_t> untestable;  // accepted untested: an endpoint is on no odometry chain
  std::size_t candidates = 0;           // loop closures considered (accepted + rejected)
  std::size_t pairs_tested = 0;         // pairs whose cycle was evaluated
  std::size_t consistent_pairs = 0;     // of those, within the gate
  std::size_t untestable_pairs = 0;     // pairs between different chains, counted as consistent
  double gate = 0.0;                    // squared Mahalanobis gate used
  bool exact = false;                   // the clique is proven maximum (false: work limit hit or heuristic)
  std::uint64_t clique_expansions = 0;  // branch-and-bound work spent

  // One line: "pcm: 412 of 459 loop closures accepted (47 rejected, 0 untestable); 105111 pairs tested, ..."
  std::string brief() const;
};

// Runs PCM over graph.edges. Throws core::UsageError when options.check() fails, and core::InputError
// (naming the edge's file and line) when an edge names a missing pose or its information is not
// positive definite or not 3x3 (2-D) / 6x6 (3-D).
PcmReport pairwise_consistency(const PoseGraph& graph, const PcmOptions& options = {});

// Odometry composed along the chains, with first-order covariance, any sub-chain in O(1).
//
// Perturbations are right-multiplied on SE(3), tangent order (rho, phi) (translation first, as graph.h):
//   T = T_hat * Exp(xi).
// An edge's covariance Sigma = information^-1 is converted to that form: in 3-D graph.h's error is
// (t - t_hat, Log(R_hat^-1 R)), so xi = diag(R_hat^T, I) * that; in 2-D g2o's EDGE_SE2 error is already
// the right perturbation (x, y, theta), embedded at rows (0, 1, 5).
// With prefixes P_n = u_0 ... u_{n-1} (P_0 = I) and increment noise xi_n, first order gives
//   P_n(noisy) = Exp(eta_n) P_n,   eta_n = sum_{m <= n} Ad(P_m) xi_{m-1},
// so the noise of T_a_b = P_a^-1 P_b is Exp(eta_b - eta_a), whose covariance S_b - S_a
// (S_n = sum_{m <= n} Ad(P_m) Sigma_{m-1} Ad(P_m)^T) is a difference of prefix sums. Ad(T) = [R, [p]x R; 0,
// R].
class OdometryChain {
 public:
  explicit OdometryChain(const PoseGraph& graph);

  struct Segment {
    geo::Pose3 T_a_b;
    Matrix6d covariance;  // of xi in T_a_b(noisy) = T_a_b * Exp(xi), order (rho, phi); 2-D: rows 0, 1, 5
  };
  // Odometry from pose a to pose b (either order); nullopt when they are not on one chain.
  std::optional<Segment> between(Key a, Key b) const;

  // Which chain a pose is on and its place there; nullopt when on no chain of two or more poses.
  struct Place {
    std::size_t chain = 0;
    std::size_t index = 0;  // position along the whole sorted pose list (monotone within a chain)
  };
  std::optional<Place> place(Key id) const;
  // P (origin of the pose's chain to the pose) and S, for the pose at place.index.
  const geo::Pose3& prefix(std::size_t index) const { return prefix_[index]; }
  const Matrix6d& prefix_covariance(std::size_t index) const { return prefix_cov_[index]; }

 private:
  std::vector<Key> keys_;  // sorted pose ids
  std::vector<std::size_t> chain_of_;
  std::vector<std::size_t> chain_size_;
  std::vector<geo::Pose3> prefix_;
  std::vector<Matrix6d> prefix_cov_;
};

// SE(3) helpers in the (rho, phi) order above, exposed for tests.
Matrix6d se3_adjoint(const geo::Pose3& T);
Vector6d se3_log(const geo::Pose3& T);
geo::Pose3 se3_exp(const Vector6d& xi);
// The right-perturbation covariance of an edge (see OdometryChain). Throws InputError naming the edge
// when the information is not positive definite or has the wrong size.
Matrix6d edge_covariance(const RelativePoseEdge& edge, Dimension dimension);

}  // namespace auvkit::posegraph
