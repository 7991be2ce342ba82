// Wrong loop closures for measuring outlier rejection (posegraph/pcm.h), and its precision and recall.
// docs/slam/outliers.md.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "posegraph/graph.h"

namespace auvkit::posegraph {

// Appends count random wrong relative-pose edges of the given kind to graph.edges and returns their
// indices. Each joins two distinct poses chosen uniformly whose ids are not consecutive (consecutive poses
// are odometry's) with a random relative pose: translation uniform in [-r, r] per axis (z = 0 in 2-D),
// r = half the diagonal of the poses' bounding box (at least 1 m); rotation uniform (yaw uniform in 2-D, a
// uniform unit quaternion in 3-D). The information is that of the graph's median loop closure by trace
// (of the median edge when there is no loop closure), so that the outliers look like the real ones.
// source.file is "injected outlier". Deterministic for a seed. Throws core::UsageError when the graph has
// fewer than three poses or no edge to copy the information from.
std::vector<std::size_t> inject_outlier_loop_closures(PoseGraph& graph, std::size_t count, std::uint64_t seed,
                                                      EdgeKind kind = EdgeKind::kLoopClosure);

// Confusion counts of a rejection, where positive = "rejected as an outlier" and the truth is the set of
// injected (known wrong) edges.
struct PrecisionRecall {
  std::size_t true_positive = 0;   // injected and rejected
  std::size_t false_positive = 0;  // genuine but rejected
  std::size_t false_negative = 0;  // injected but accepted
  std::size_t true_negative = 0;   // genuine and accepted
  // TP / (TP + FP); 1 when nothing was rejected.
  double precision() const;
  // TP / (TP + FN); 1 when nothing was injected.
  double recall() const;
};

// Scores a decision over candidate edges (accepted and rejected are edge indices, disjoint) against the
// injected set. An injected index in neither list is a UsageError (it was not a candidate).
PrecisionRecall score_rejection(const std::vector<std::size_t>& accepted,
                                const std::vector<std::size_t>& rejected,
                                const std::vector<std::size_t>& injected);

}  // namespace auvkit::posegraph
