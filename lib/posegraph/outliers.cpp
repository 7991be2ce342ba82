#include "posegraph/outliers.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <unordered_set>

#include "core/error.h"

namespace auvkit::posegraph {

namespace {
double uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }
}  // namespace

std::vector<std::size_t> inject_outlier_loop_closures(PoseGraph& graph, std::size_t count, std::uint64_t seed,
                                                      EdgeKind kind) {
  const auto& poses = graph.poses();
  if (poses.size() < 3)
    throw core::UsageError("inject_outlier_loop_closures: the graph has " + std::to_string(poses.size()) +
                           " poses, at least 3 are needed");
  if (graph.edges.empty())
    throw core::UsageError(
        "inject_outlier_loop_closures: the graph has no edge to take the information from");

  // The median loop closure by information trace (all edges when there is none).
  std::vector<std::size_t> pool;
  for (std::size_t e = 0; e < graph.edges.size(); ++e)
    if (graph.edges[e].kind == EdgeKind::kLoopClosure) pool.push_back(e);
  if (pool.empty())
    for (std::size_t e = 0; e < graph.edges.size(); ++e) pool.push_back(e);
  std::sort(pool.begin(), pool.end(), [&](std::size_t a, std::size_t b) {
    return graph.edges[a].information.trace() < graph.edges[b].information.trace();
  });
  const Eigen::MatrixXd information = graph.edges[pool[pool.size() / 2]].information;

  Eigen::Vector3d lo = poses.front().T_world_body.p_m, hi = lo;
  for (const PoseVertex& v : poses) {
    lo = lo.cwiseMin(v.T_world_body.p_m);
    hi = hi.cwiseMax(v.T_world_body.p_m);
  }
  const double r = std::max(1.0, 0.5 * (hi - lo).norm());

  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  std::vector<std::size_t> added;
  while (added.size() < count) {
    const Key from = poses[rng() % poses.size()].id;
    const Key to = poses[rng() % poses.size()].id;
    if (from == to || from - to == 1 || to - from == 1) continue;
    RelativePoseEdge edge;
    edge.from = from;
    edge.to = to;
    edge.kind = kind;
    edge.information = information;
    edge.source.file = "injected outlier";
    Eigen::Vector3d t(r * (2 * uniform01(rng) - 1), r * (2 * uniform01(rng) - 1),
                      r * (2 * uniform01(rng) - 1));
    if (graph.planar()) {
      t.z() = 0;
      edge.T_from_to = planar_pose(t.x(), t.y(), M_PI * (2 * uniform01(rng) - 1));
    } else {
      // A normalised 4-D Gaussian is uniform on the unit quaternions, hence on the rotations.
      Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
      edge.T_from_to.q = q.normalized();
      edge.T_from_to.p_m = t;
    }
    added.push_back(graph.edges.size());
    graph.edges.push_back(std::move(edge));
  }
  return added;
}

double PrecisionRecall::precision() const {
  const std::size_t rejected = true_positive + false_positive;
  return rejected == 0 ? 1.0 : static_cast<double>(true_positive) / static_cast<double>(rejected);
}

double PrecisionRecall::recall() const {
  const std::size_t outliers = true_positive + false_negative;
  return outliers == 0 ? 1.0 : static_cast<double>(true_positive) / static_cast<double>(outliers);
}

PrecisionRecall score_rejection(const std::vector<std::size_t>& accepted,
                                const std::vector<std::size_t>& rejected,
                                const std::vector<std::size_t>& injected) {
  const std::unordered_set<std::size_t> wrong(injected.begin(), injected.end());
  const std::unordered_set<std::size_t> accepted_set(accepted.begin(), accepted.end());
  const std::unordered_set<std::size_t> rejected_set(rejected.begin(), rejected.end());
  for (std::size_t e : injected)
    if (!accepted_set.count(e) && !rejected_set.count(e))
      throw core::UsageError("score_rejection: injected edge " + std::to_string(e) +
                             " is neither accepted nor rejected (not a candidate)");
  PrecisionRecall pr;
  for (std::size_t e : rejected) (wrong.count(e) ? pr.true_positive : pr.false_positive)++;
  for (std::size_t e : accepted) (wrong.count(e) ? pr.false_negative : pr.true_negative)++;
  return pr;
}

}  // namespace auvkit::posegraph
