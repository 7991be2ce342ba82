// A posegraph::PoseGraph as the auvkit.PoseGraph message (proto/auvkit/slam.proto, topic /slam/graph):
// every node with its estimate and, when computed, its marginal covariance; every factor with its
// measurement in the layout slam.proto documents and its information matrix row-major.
#pragma once

#include <vector>

#include "auvkit/slam.pb.h"
#include "posegraph/graph.h"
#include "slam/solver.h"

namespace auvkit::tools {

auvkit::PoseGraph to_graph_message(const posegraph::PoseGraph& graph, const slam::SolveReport& report,
                                   uint64_t stamp_ns);

}  // namespace auvkit::tools
