// The SE-Sync objective (Rosen, Carlone, Bandeira, Leonard, IJRR 2019), the accuracy yardstick of issue 7,
// and the usual chi2 of the relative-pose edges (docs/slam/objective.md).
//
//   F(t, R) = sum_e  kappa_e ||R_j - R_i R~_ij||_F^2  +  tau_e ||t_j - t_i - R_i t~_ij||_2^2
//
// with no 1/2, and SE-Sync's isotropic weights from the blocks of each edge's information matrix
// (the translation-rotation cross block is ignored):
//   2-D: tau = 2 / tr(Omega_tt^-1),  kappa = Omega(2, 2)            (Omega_tt = top-left 2x2)
//   3-D: tau = 3 / tr(Omega_tt^-1),  kappa = 3 / (2 tr(Omega_RR^-1)) (top-left / bottom-right 3x3)
// F is evaluated at the graph's current pose values over its relative-pose edges only (no priors, no
// other factors, no robust losses). It is invariant under a global rigid motion, so no alignment is needed.
#pragma once

#include <cstddef>
#include <string>

#include "posegraph/graph.h"

namespace auvkit::posegraph {

struct SeSyncObjective {
  double total = 0.0;        // rotation + translation
  double rotation = 0.0;     // sum kappa ||R_j - R_i R~||_F^2
  double translation = 0.0;  // sum tau ||t_j - t_i - R_i t~||^2
  std::size_t edges = 0;     // relative-pose edges summed
};

// SE-Sync's isotropic weights of one edge (formulas above). Throws core::InputError naming the edge when
// the information matrix has the wrong size or a block whose trace of inverse is not a positive number
// (singular or negative-definite block: the weight would be infinite or negative).
struct SeSyncWeights {
  double tau = 0.0;    // translation weight, 1/m^2
  double kappa = 0.0;  // rotation weight, dimensionless
};
SeSyncWeights sesync_weights(const RelativePoseEdge& edge, Dimension dimension);

// F at the graph's pose values. Throws core::InputError naming the edge (from->to and its SourceRef) when
// an edge names a pose that is not in the graph, or when its weights are invalid (sesync_weights).
SeSyncObjective sesync_objective(const PoseGraph& graph);

// The usual weighted squared error, sum_e r_e^T Omega_e r_e with the full information matrix and the
// residual convention of graph.h:
//   2-D: r = (R_i^T (t_j - t_i) - t~, wrap(theta_j - theta_i - dtheta))
//   3-D: r = (R_i^T (t_j - t_i) - t~, 2 vec(q~^-1 q_i^-1 q_j)), quaternion sign chosen with w >= 0.
// This is twice a Ceres cost (Ceres reports 1/2 sum ||S r||^2). In 3-D with isotropic blocks and no cross
// block it equals F exactly; in 2-D F weighs rotation about twice as much. Same errors as sesync_objective.
double chi2(const PoseGraph& graph);

namespace objective_internal {
// "edge 3->7 (torus3D.g2o:5012)", for messages about an edge (shared with initialization.cpp).
std::string edge_label(const RelativePoseEdge& edge);
// The core::InputError for an edge: file and line from its SourceRef, message prefixed with `stage`.
[[noreturn]] void throw_edge_error(const std::string& stage, const RelativePoseEdge& edge,
                                   const std::string& what);
}  // namespace objective_internal

}  // namespace auvkit::posegraph
