// Initial pose values for the nonlinear solver (docs/slam/initialization.md): chordal relaxation
// (Carlone, Tron, Daniilidis, Dellaert, ICRA 2015), a minimum-uncertainty spanning tree, or odometry
// composition. Gauss-Newton from such a start reaches the global optimum of the standard benchmarks where
// it does not from odometry (torus3D, city10000).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

#include "posegraph/graph.h"

namespace auvkit::posegraph {

struct InitializationOptions {
  enum class Method {
    kChordal,       // relaxed rotations by linear least squares, projected to SO(d), then translations
    kSpanningTree,  // compose measurements along a Dijkstra tree, edge cost = trace(Omega^-1)
    kOdometry,      // compose kOdometry edges from the anchor; other edges only to reach what they miss
  };
  // Which initialisation. Default kChordal.
  Method method = Method::kChordal;
  // Chordal only: weight each edge's rotation and translation rows by SE-Sync's isotropic kappa and tau
  // (posegraph/objective.h, from the information blocks), so the relaxation minimises a relaxed F;
  // false weighs every edge 1. Default true.
  bool chordal_weighted = true;
  // How many unreached pose ids the report lists (unreached_examples). Count; default 10, must be >= 1.
  std::size_t max_unreached_examples = 10;

  // nullopt when valid, else "init.<field> = <value>, must be ...".
  std::optional<std::string> check() const;
};

// "chordal", "spanning_tree", "odometry".
std::string method_name(InitializationOptions::Method method);

struct InitializationReport {
  std::string method;                 // method_name() of the method used
  std::size_t poses_initialised = 0;  // poses whose value was overwritten (not anchors, not unreached)
  std::size_t anchors = 0;            // poses kept as they were: the fixed ones, else the first pose
  std::size_t landmarks_initialised = 0;
  std::size_t unreached = 0;            // poses not connected to an anchor by relative-pose edges (untouched)
  std::vector<Key> unreached_examples;  // the first max_unreached_examples of them, in pose order
  double seconds = 0.0;                 // wall time of initialize()
};

// Overwrites the values of the graph's poses that are not anchors, then the landmark positions.
// - Anchors: the fixed poses if any, else the first pose in poses() order; they keep their current value
//   and so fix the gauge.
// - Only relative-pose edges (graph.edges) are used; priors and the other factor kinds are ignored.
// - Poses with no chain of edges to an anchor are left untouched and counted in the report (the solver
//   names them as unconstrained); initialize() does not throw for them.
// - Each landmark is placed from the first observation (graph.observations order) whose pose has a value
//   (anchor or initialised): p_world = T_world_body * p_body (z = 0 in 2-D).
// Throws core::UsageError for invalid options, core::InputError naming the edge or observation when one
// names a vertex that is not in the graph, or (chordal, weighted) when an edge's SE-Sync weights are
// invalid (sesync_weights). An empty graph gives an empty report.
InitializationReport initialize(PoseGraph& graph, const InitializationOptions& options = {});

}  // namespace auvkit::posegraph
