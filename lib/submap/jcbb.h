// Data association for EKF-SLAM: Joint Compatibility Branch and Bound (Neira & Tardos 2001, "Data
// association in stochastic mapping using the joint compatibility test", IEEE T-RA 17(6)), and plain
// individual-compatibility nearest neighbour to compare against (docs/slam/submaps.md).
//
// The problem is stated over candidate pairings (observation i, feature j), each with its innovation
// nu_ij = z_i - h_j(x) (dimension d), and the covariance of all candidates' innovations stacked:
//   Cov(nu_a, nu_b) = H_a P H_b^T + [obs(a) == obs(b)] R_obs(a)
// so the correlations through the vehicle (and, between submaps, through the map) are the caller's to
// state once. A hypothesis pairs each observation with at most one feature and each feature with at most
// one observation; it is jointly compatible when
//   D^2_H = nu_H^T S_H^-1 nu_H < chi2_{d |H|, joint_probability}.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace auvkit::submap {

struct JcbbOptions {
  // Individual compatibility gate: a pairing is considered only when its own Mahalanobis distance is
  // below the chi-square quantile of this probability (dof d); default 0.99.
  double individual_probability = 0.99;
  // Joint compatibility gate on the whole hypothesis (dof d |H|); default 0.99.
  double joint_probability = 0.99;
  // The search stops after visiting this many nodes and returns the best hypothesis found so far
  // (JcbbResult::complete = false); default 20000 (a bound on the run time:
  // the usual search visits tens of nodes).
  std::size_t max_nodes = 20000;

  std::optional<std::string> check() const;
};

struct JcbbCandidate {
  std::size_t observation = 0;  // in [0, observations)
  std::size_t feature = 0;      // any id; distinct features have distinct ids
  Eigen::VectorXd innovation;   // nu = z - h(x), dimension d (the same for every candidate)
};

struct JcbbProblem {
  std::size_t observations = 0;
  std::vector<JcbbCandidate> candidates;
  // (d * candidates.size())^2: the joint covariance of the stacked candidate innovations, candidate k
  // occupying rows and columns [d k, d k + d). Symmetric positive definite on every block a
  // hypothesis can select.
  Eigen::MatrixXd innovation_covariance;
};

struct JcbbResult {
  // For each observation, the index into JcbbProblem::candidates of its pairing, or nullopt.
  std::vector<std::optional<std::size_t>> pairing;
  std::size_t pairings = 0;
  double joint_nis = 0.0;                   // D^2 of the chosen hypothesis (0 when empty)
  std::size_t individually_compatible = 0;  // candidates that passed the individual gate
  std::size_t nodes = 0;                    // branch-and-bound nodes visited
  bool complete = true;                     // false: max_nodes reached, the result may not be the best
};

// Checks the problem's shape: a candidate's observation out of range, innovation dimensions that
// differ, or a covariance of the wrong size throw core::UsageError ("jcbb: ...").
void check_problem(const JcbbProblem& problem);

// The hypothesis with the most pairings that passes the joint test; among equally large ones, the one
// with the smallest D^2. Observations are branched in index order, each first on its individually
// compatible features (closest first), then on "unpaired", pruned when the pairings so far plus the
// observations left cannot beat the best.
JcbbResult jcbb(const JcbbProblem& problem, const JcbbOptions& options = {});

// Individual compatibility nearest neighbour: each observation takes its individually compatible
// candidate of smallest Mahalanobis distance, independently of the others (two observations may take
// the same feature). JcbbResult::joint_nis is that hypothesis' D^2 (its joint test is not applied).
JcbbResult nearest_neighbour(const JcbbProblem& problem, const JcbbOptions& options = {});

// D^2 of a hypothesis given as indices into problem.candidates (any order); +infinity when its
// covariance block is not positive definite.
double joint_nis(const JcbbProblem& problem, const std::vector<std::size_t>& hypothesis);

// Whether a hypothesis passes the joint test at options.joint_probability.
bool jointly_compatible(const JcbbProblem& problem, const std::vector<std::size_t>& hypothesis,
                        const JcbbOptions& options = {});

}  // namespace auvkit::submap
