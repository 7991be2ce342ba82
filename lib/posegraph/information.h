// Information matrices: checking that every factor's information is symmetric positive definite, and
// repairing (or rejecting) the ones that are not, with a warning that names the factor.
//
// A least-squares factor whitens its residual r by an upper-triangular U with U^T U = Omega (the upper
// Cholesky factor), so that |U r|^2 = r^T Omega r. That needs Omega symmetric positive definite. Real
// files break this: 5021 of cubicle.g2o's 16869 edges are indefinite (docs/slam/posegraph.md).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "posegraph/graph.h"

namespace auvkit::posegraph {

enum class InformationRepair {
  kReject,        // drop the factor (with a warning); the graph may come apart
  kClipEigen,     // nearest symmetric matrix with eigenvalues >= floor (Higham 1988)
  kDropCoupling,  // zero the off-diagonal terms of the offending blocks, then clip if still not PD
  kFail,          // throw core::InputError naming the first bad factor
};
std::string to_string(InformationRepair repair);                    // "reject", "clip", "decouple", "fail"
InformationRepair parse_information_repair(std::string_view text);  // throws core::UsageError

struct InformationOptions {
  InformationRepair repair = InformationRepair::kDropCoupling;
  // An eigenvalue below relative_floor * (largest eigenvalue) counts as not positive definite, and
  // clipping raises it to that floor. Dimensionless, default 1e-12 (parking-garage.g2o has a valid edge
  // at 4e-10, which must pass untouched).
  double relative_floor = 1e-12;
  std::optional<std::string> check() const;
};

// Whether a symmetric matrix is positive definite in the sense above (finite, symmetric within 1e-9
// relative, smallest eigenvalue >= relative_floor * largest).
bool is_positive_definite(const Eigen::MatrixXd& information, double relative_floor = 1e-12);

// The repaired matrix (PD by construction), or nullopt for kReject/kFail.
std::optional<Eigen::MatrixXd> repair_information(const Eigen::MatrixXd& information,
                                                  InformationRepair repair, double relative_floor);

struct InformationReport {
  std::size_t checked = 0;
  std::size_t repaired = 0;
  std::size_t rejected = 0;
  // One line per bad factor, naming it ("edge 1->2 (cubicle.g2o:5752): smallest eigenvalue -1.1e5 of
  // 1.6e5; decoupled"), at most max_warnings of them; the counts above are complete.
  std::vector<std::string> warnings;
  static constexpr std::size_t max_warnings = 20;
};

// Checks every factor of the graph and repairs or removes the bad ones in place.
// With kFail, throws core::InputError naming the first bad factor.
InformationReport check_information(PoseGraph& graph, const InformationOptions& options = {});

// A factor's name for messages: "edge 1->2 (cubicle.g2o:5752)".
std::string describe_edge(const RelativePoseEdge& edge);

}  // namespace auvkit::posegraph
