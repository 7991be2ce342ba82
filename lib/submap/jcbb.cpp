#include "submap/jcbb.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>

#include "core/error.h"
#include "core/statistics.h"

namespace auvkit::submap {

std::optional<std::string> JcbbOptions::check() const {
  auto in_unit = [](double p) { return p > 0.0 && p < 1.0; };
  if (!in_unit(individual_probability)) {
    return "jcbb.individual_probability = " + std::to_string(individual_probability) + ", must be in (0, 1)";
  }
  if (!in_unit(joint_probability)) {
    return "jcbb.joint_probability = " + std::to_string(joint_probability) + ", must be in (0, 1)";
  }
  if (max_nodes < 1) return "jcbb.max_nodes = 0, must be >= 1";
  return std::nullopt;
}

namespace {

std::size_t innovation_dim(const JcbbProblem& problem) {
  return problem.candidates.empty() ? 0 : static_cast<std::size_t>(problem.candidates[0].innovation.size());
}

void require_options(const JcbbOptions& options) {
  if (auto error = options.check()) throw core::UsageError(*error);
}

// D^2 = nu_H^T S_H^-1 nu_H over the candidates in `hypothesis`.
double nis_of(const JcbbProblem& problem, const std::vector<std::size_t>& hypothesis) {
  if (hypothesis.empty()) return 0.0;
  const std::size_t d = innovation_dim(problem);
  const std::size_t n = d * hypothesis.size();
  Eigen::VectorXd nu(n);
  Eigen::MatrixXd S(n, n);
  for (std::size_t a = 0; a < hypothesis.size(); ++a) {
    nu.segment(d * a, d) = problem.candidates[hypothesis[a]].innovation;
    for (std::size_t b = 0; b < hypothesis.size(); ++b) {
      S.block(d * a, d * b, d, d) =
          problem.innovation_covariance.block(d * hypothesis[a], d * hypothesis[b], d, d);
    }
  }
  const Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return std::numeric_limits<double>::infinity();
  return nu.dot(llt.solve(nu));
}

// chi2 quantiles by degrees of freedom, computed once per search.
class Gate {
 public:
  Gate(double probability, std::size_t dim) : probability_(probability), dim_(dim) {}
  double operator()(std::size_t pairings) {
    if (pairings >= cache_.size()) cache_.resize(pairings + 1, -1.0);
    if (cache_[pairings] < 0.0) {
      cache_[pairings] = core::chi_square_quantile(probability_, static_cast<int>(dim_ * pairings));
    }
    return cache_[pairings];
  }

 private:
  double probability_;
  std::size_t dim_;
  std::vector<double> cache_;
};

// Individually compatible candidates per observation, closest first.
std::vector<std::vector<std::pair<double, std::size_t>>> compatible_by_observation(const JcbbProblem& problem,
                                                                                   const JcbbOptions& options,
                                                                                   std::size_t& count) {
  std::vector<std::vector<std::pair<double, std::size_t>>> by_obs(problem.observations);
  count = 0;
  if (problem.candidates.empty()) return by_obs;
  const double gate =
      core::chi_square_quantile(options.individual_probability, static_cast<int>(innovation_dim(problem)));
  for (std::size_t k = 0; k < problem.candidates.size(); ++k) {
    const double d2 = nis_of(problem, {k});
    if (d2 < gate) {
      by_obs[problem.candidates[k].observation].emplace_back(d2, k);
      ++count;
    }
  }
  for (auto& list : by_obs) std::sort(list.begin(), list.end());
  return by_obs;
}

struct Search {
  const JcbbProblem& problem;
  const JcbbOptions& options;
  const std::vector<std::vector<std::pair<double, std::size_t>>>& compatible;
  Gate gate;
  std::vector<std::size_t> current;  // candidate indices
  std::vector<std::size_t> used_features;
  std::vector<std::size_t> best;
  double best_nis = std::numeric_limits<double>::infinity();
  std::size_t nodes = 0;
  bool complete = true;

  void visit(std::size_t observation, double current_nis) {
    if (nodes >= options.max_nodes) {
      complete = false;
      return;
    }
    ++nodes;
    if (observation == problem.observations) {
      if (current.size() > best.size() || (current.size() == best.size() && current_nis < best_nis)) {
        best = current;
        best_nis = current_nis;
      }
      return;
    }
    for (const auto& [d2, k] : compatible[observation]) {
      const std::size_t feature = problem.candidates[k].feature;
      if (std::find(used_features.begin(), used_features.end(), feature) != used_features.end()) continue;
      current.push_back(k);
      const double nis = nis_of(problem, current);
      if (nis < gate(current.size())) {
        used_features.push_back(feature);
        visit(observation + 1, nis);
        used_features.pop_back();
      }
      current.pop_back();
    }
    // Leaving this observation unpaired can only win if the observations left could still give more
    // pairings than the best, or as many with a smaller D^2 (D^2 only grows with more pairings).
    const std::size_t reachable = current.size() + (problem.observations - observation - 1);
    if (reachable > best.size() || (reachable == best.size() && current_nis < best_nis)) {
      visit(observation + 1, current_nis);
    }
  }
};

JcbbResult result_from(const JcbbProblem& problem, const std::vector<std::size_t>& hypothesis) {
  JcbbResult result;
  result.pairing.assign(problem.observations, std::nullopt);
  for (std::size_t k : hypothesis) result.pairing[problem.candidates[k].observation] = k;
  result.pairings = hypothesis.size();
  result.joint_nis = nis_of(problem, hypothesis);
  return result;
}

}  // namespace

void check_problem(const JcbbProblem& problem) {
  const std::size_t d = innovation_dim(problem);
  for (std::size_t k = 0; k < problem.candidates.size(); ++k) {
    const auto& c = problem.candidates[k];
    if (c.observation >= problem.observations) {
      std::ostringstream s;
      s << "jcbb: candidate " << k << " names observation " << c.observation << " of "
        << problem.observations;
      throw core::UsageError(s.str());
    }
    if (static_cast<std::size_t>(c.innovation.size()) != d || d == 0) {
      std::ostringstream s;
      s << "jcbb: candidate " << k << " has an innovation of dimension " << c.innovation.size()
        << ", candidate 0 has " << d << " (must be equal and > 0)";
      throw core::UsageError(s.str());
    }
  }
  const auto n = static_cast<Eigen::Index>(d * problem.candidates.size());
  if (problem.innovation_covariance.rows() != n || problem.innovation_covariance.cols() != n) {
    std::ostringstream s;
    s << "jcbb: innovation_covariance is " << problem.innovation_covariance.rows() << " x "
      << problem.innovation_covariance.cols() << ", must be " << n << " x " << n;
    throw core::UsageError(s.str());
  }
}

double joint_nis(const JcbbProblem& problem, const std::vector<std::size_t>& hypothesis) {
  check_problem(problem);
  for (std::size_t k : hypothesis) {
    if (k >= problem.candidates.size()) {
      throw core::UsageError("jcbb: hypothesis names candidate " + std::to_string(k) + " of " +
                             std::to_string(problem.candidates.size()));
    }
  }
  return nis_of(problem, hypothesis);
}

bool jointly_compatible(const JcbbProblem& problem, const std::vector<std::size_t>& hypothesis,
                        const JcbbOptions& options) {
  require_options(options);
  const double nis = joint_nis(problem, hypothesis);
  if (hypothesis.empty()) return true;
  return nis < core::chi_square_quantile(options.joint_probability,
                                         static_cast<int>(innovation_dim(problem) * hypothesis.size()));
}

JcbbResult jcbb(const JcbbProblem& problem, const JcbbOptions& options) {
  require_options(options);
  check_problem(problem);
  std::size_t compatible_count = 0;
  const auto compatible = compatible_by_observation(problem, options, compatible_count);
  Search search{problem, options, compatible, Gate(options.joint_probability, innovation_dim(problem)),
                {},      {},      {},         std::numeric_limits<double>::infinity(),
                0,       true};
  if (!problem.candidates.empty()) search.visit(0, 0.0);
  JcbbResult result = result_from(problem, search.best);
  result.individually_compatible = compatible_count;
  result.nodes = search.nodes;
  result.complete = search.complete;
  return result;
}

JcbbResult nearest_neighbour(const JcbbProblem& problem, const JcbbOptions& options) {
  require_options(options);
  check_problem(problem);
  std::size_t compatible_count = 0;
  const auto compatible = compatible_by_observation(problem, options, compatible_count);
  std::vector<std::size_t> hypothesis;
  for (const auto& list : compatible) {
    if (!list.empty()) hypothesis.push_back(list.front().second);
  }
  JcbbResult result = result_from(problem, hypothesis);
  result.individually_compatible = compatible_count;
  result.nodes = problem.observations;
  return result;
}

}  // namespace auvkit::submap
