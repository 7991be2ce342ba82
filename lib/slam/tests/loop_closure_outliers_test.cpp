// Loop-closure outlier rejection measured on the real benchmark graphs: wrong loop closures injected
// (posegraph/outliers.h: random pose pairs, random relative poses, a typical loop closure's information),
// then GNC, PCM and PCM followed by GNC decide, and the decisions are scored against the injected set.
// Positive = "rejected". The table in docs/slam/outliers.md comes from
//   AUVKIT_OUTLIER_TABLE=1 build/lib/slam/slam_outlier_tests --gtest_filter='*Table'
// (AUVKIT_OUTLIER_TABLE=sphere measures only the graphs whose name contains "sphere").
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "posegraph/graph_io.h"
#include "posegraph/initialization.h"
#include "posegraph/outliers.h"
#include "posegraph/pcm.h"
#include "slam/solver.h"
#include "testing/testing.h"

namespace auvkit::slam {
namespace {

using posegraph::PoseGraph;

struct Outcome {
  posegraph::PrecisionRecall score;
  double seconds = 0.0;
};

std::vector<std::size_t> loop_closures(const PoseGraph& g) {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < g.edges.size(); ++i)
    if (g.edges[i].kind == posegraph::EdgeKind::kLoopClosure) out.push_back(i);
  return out;
}

// Accepted = the loop closures not rejected.
posegraph::PrecisionRecall score(const PoseGraph& g, const std::vector<std::size_t>& rejected,
                                 const std::vector<std::size_t>& injected) {
  const std::set<std::size_t> out(rejected.begin(), rejected.end());
  std::vector<std::size_t> accepted;
  for (std::size_t i : loop_closures(g))
    if (!out.count(i)) accepted.push_back(i);
  return posegraph::score_rejection(accepted, rejected, injected);
}

Outcome run_gnc(PoseGraph g, const std::vector<std::size_t>& injected) {
  posegraph::initialize(g);
  SolverOptions o;
  o.gnc.enabled = true;
  const SolveReport r = optimize(g, o);
  return {score(g, r.rejected_loop_closures, injected), r.seconds};
}

Outcome run_pcm(const PoseGraph& g, const std::vector<std::size_t>& injected) {
  const auto r = posegraph::pairwise_consistency(g);
  return {score(g, r.rejected, injected), 0.0};
}

// PCM first, then GNC on what PCM kept: the two decisions together, indices of the original graph.
Outcome run_pcm_gnc(PoseGraph g, const std::vector<std::size_t>& injected) {
  const auto pcm = posegraph::pairwise_consistency(g);
  const std::set<std::size_t> dropped(pcm.rejected.begin(), pcm.rejected.end());
  PoseGraph kept = g;
  kept.edges.clear();
  std::vector<std::size_t> original;  // kept edge -> index in g
  for (std::size_t i = 0; i < g.edges.size(); ++i) {
    if (dropped.count(i)) continue;
    kept.edges.push_back(g.edges[i]);
    original.push_back(i);
  }
  posegraph::initialize(kept);
  SolverOptions o;
  o.gnc.enabled = true;
  const SolveReport r = optimize(kept, o);
  std::vector<std::size_t> rejected = pcm.rejected;
  for (std::size_t k : r.rejected_loop_closures) rejected.push_back(original[k]);
  std::sort(rejected.begin(), rejected.end());
  return {score(g, rejected, injected), r.seconds};
}

// The Vertigo ring (434 poses, 26 genuine loop closures) with 50 wrong ones: PCM alone keeps every genuine
// closure and misses a few outliers (docs/slam/outliers.md); GNC after PCM must catch what PCM let through
// and still keep the genuine ones.
TEST(LoopClosureOutliers, PcmThenGncOnTheRingWith50Outliers) {
  AUVKIT_REQUIRE_SHARED(path, "posegraph/vertigo/ring/originalDataset_ring.g2o");
  PoseGraph g = posegraph::read_graph(path);
  const auto injected = posegraph::inject_outlier_loop_closures(g, 50, 1050);
  const Outcome pcm = run_pcm(g, injected);
  const Outcome both = run_pcm_gnc(g, injected);
  EXPECT_EQ(pcm.score.false_positive, 0u);
  EXPECT_EQ(both.score.false_positive, 0u);
  EXPECT_GE(both.score.true_positive, pcm.score.true_positive);
  EXPECT_GE(both.score.recall(), 0.95)
      << "TP " << both.score.true_positive << " FN " << both.score.false_negative;
}

TEST(LoopClosureOutliers, Table) {
  const char* table = std::getenv("AUVKIT_OUTLIER_TABLE");
  if (!table) GTEST_SKIP() << "set AUVKIT_OUTLIER_TABLE=1 to measure the table";
  // Any value but 1 keeps only the graphs whose name contains it (AUVKIT_OUTLIER_TABLE=sphere).
  const std::string only = std::string(table) == "1" ? "" : table;
  const std::vector<std::pair<const char*, const char*>> graphs = {
      {"ring", "posegraph/vertigo/ring/originalDataset_ring.g2o"},
      {"ringCity", "posegraph/vertigo/ringCity/originalDataset_ringCity.g2o"},
      {"manhattan (Olson)", "posegraph/vertigo/manhattan/manhattanOlson3500_Olson.g2o"},
      {"intel", "posegraph/se-sync/intel.g2o"},
      {"sphere2500 (3-D)", "posegraph/se-sync/sphere2500.g2o"},
  };
  std::printf("| graph | outliers | method | TP | FP | FN | precision | recall | solve s |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|\n");
  for (const auto& [name, relative] : graphs) {
    const auto path = testing::shared_data(relative);
    if (!std::filesystem::exists(path) || std::string(name).find(only) == std::string::npos) continue;
    for (std::size_t count : {10, 50, 100}) {
      PoseGraph g = posegraph::read_graph(path);
      const auto injected = posegraph::inject_outlier_loop_closures(g, count, 1000 + count);
      const std::vector<std::pair<const char*, Outcome>> rows = {{"pcm", run_pcm(g, injected)},
                                                                 {"gnc", run_gnc(g, injected)},
                                                                 {"pcm+gnc", run_pcm_gnc(g, injected)}};
      for (const auto& [method, o] : rows) {
        std::printf("| %s | %zu | %s | %zu | %zu | %zu | %.3f | %.3f | %.2f |\n", name, count, method,
                    o.score.true_positive, o.score.false_positive, o.score.false_negative,
                    o.score.precision(), o.score.recall(), o.seconds);
        std::fflush(stdout);
      }
    }
  }
}

}  // namespace
}  // namespace auvkit::slam
