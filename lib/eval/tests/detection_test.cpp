#include "eval/detection.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"

namespace auvkit::eval {
namespace {

ObjectPoint obj(uint64_t id, const std::string& cls, double x, double y, double z = 0.0, double score = 1.0) {
  return {id, cls, {x, y, z}, score};
}

// Three true objects on a line and four detections:
//   A (0, 0) mine_like     d0 (0.5, 0) mine_like   0.5 m from A
//   B (10, 0) rock         d1 (10, 1.5) mine_like  1.5 m from B (wrong class)
//   C (20, 0) mine_like    d2 (50, 0) rock         near nothing
//                          d3 (0, -1) mine_like    1.0 m from A (a duplicate)
std::vector<ObjectPoint> truth() {
  return {obj(1, "mine_like", 0, 0), obj(2, "rock", 10, 0), obj(3, "mine_like", 20, 0)};
}
std::vector<ObjectPoint> detections() {
  return {obj(10, "mine_like", 0.5, 0), obj(11, "mine_like", 10, 1.5), obj(12, "rock", 50, 0),
          obj(13, "mine_like", 0, -1)};
}

TEST(DetectionOptions, DefaultsValidateAndBadValuesAreNamed) {
  EXPECT_NO_THROW(DetectionEvalOptions{}.validate());
  DetectionEvalOptions o;
  o.matching_radius_m = -1;
  try {
    o.validate();
    FAIL();
  } catch (const core::UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("eval.detection.matching_radius_m = -1"), std::string::npos);
  }
}

TEST(Detection, CountsMatchesByHandOverall) {
  DetectionEvalOptions o;
  o.surveyed_area_m2 = 0.5e6;  // 0.5 km^2
  const DetectionResult r = evaluate_detections(detections(), truth(), o);
  // Pairs within 2 m: d0-A 0.5, d3-A 1.0, d1-B 1.5. A maximum matching has 2 pairs (A can take only one
  // of d0, d3); the cheapest is d0-A + d1-B = 2.0.
  EXPECT_EQ(r.overall.true_positives, 2u);
  EXPECT_EQ(r.overall.false_positives, 2u);         // d2, d3
  EXPECT_EQ(r.overall.false_negatives, 1u);         // C
  EXPECT_DOUBLE_EQ(r.overall.precision(), 0.5);     // 2 / 4
  EXPECT_DOUBLE_EQ(r.overall.recall(), 2.0 / 3.0);  // 2 / 3
  EXPECT_DOUBLE_EQ(r.overall.f1(), 4.0 / 7.0);      // 2*2 / (2*2 + 2 + 1)
  EXPECT_DOUBLE_EQ(r.false_alarms_per_km2, 4.0);    // 2 / 0.5
  // Localization: distances 0.5 and 1.5: mean 1, RMSE sqrt((0.25 + 2.25) / 2) = sqrt(1.25), max 1.5.
  EXPECT_DOUBLE_EQ(r.localization_m.mean, 1.0);
  EXPECT_DOUBLE_EQ(r.localization_m.rmse, std::sqrt(1.25));
  EXPECT_DOUBLE_EQ(r.localization_m.max, 1.5);
  // Offsets (0.5, 0, 0) and (0, 1.5, 0): mean (0.25, 0.75, 0).
  EXPECT_NEAR((r.mean_offset_m - Eigen::Vector3d(0.25, 0.75, 0)).norm(), 0.0, 1e-12);
  ASSERT_EQ(r.matches.size(), 2u);
  EXPECT_EQ(r.matches[0].detection, 0u);
  EXPECT_EQ(r.matches[0].truth, 0u);
  EXPECT_EQ(r.matches[1].detection, 1u);
  EXPECT_EQ(r.matches[1].truth, 1u);
}

TEST(Detection, MatchesOnlyWithinAClassPerClass) {
  const DetectionResult r = evaluate_detections(detections(), truth(), {});
  ASSERT_EQ(r.classes.size(), 2u);
  // mine_like: detections d0, d1, d3; truths A, C; only d0-A or d3-A can pair: TP 1, FP 2, FN 1.
  const ClassDetectionResult& mine = r.classes[0];
  EXPECT_EQ(mine.class_name, "mine_like");
  EXPECT_EQ(mine.counts.true_positives, 1u);
  EXPECT_EQ(mine.counts.false_positives, 2u);
  EXPECT_EQ(mine.counts.false_negatives, 1u);
  EXPECT_DOUBLE_EQ(mine.counts.precision(), 1.0 / 3.0);
  EXPECT_DOUBLE_EQ(mine.counts.recall(), 0.5);
  EXPECT_DOUBLE_EQ(mine.recall_any_class, 0.5);  // A found overall, C not
  EXPECT_DOUBLE_EQ(mine.localization_m.mean, 0.5);
  // rock: detection d2 and truth B, 40 m apart: nothing matched; but B was found by d1 overall.
  const ClassDetectionResult& rock = r.classes[1];
  EXPECT_EQ(rock.class_name, "rock");
  EXPECT_EQ(rock.counts.true_positives, 0u);
  EXPECT_DOUBLE_EQ(rock.counts.precision(), 0.0);
  EXPECT_DOUBLE_EQ(rock.counts.f1(), 0.0);
  EXPECT_DOUBLE_EQ(rock.recall_any_class, 1.0);
}

TEST(Detection, HungarianFindsTheMatchGreedyMisses) {
  // D0 (1, 0) is nearest to T0 (1 m) but could also take T1 (2.5, 0) at 1.5 m; D1 (-1.2, 0) can only
  // take T0 (1.2 m; T1 is 3.7 m away). Greedy pairs D0-T0 first and leaves D1 alone: 1 match.
  // Hungarian: D0-T1 + D1-T0, 2 matches.
  const std::vector<ObjectPoint> t = {obj(1, "", 0, 0), obj(2, "", 2.5, 0)};
  const std::vector<ObjectPoint> d = {obj(1, "", 1, 0), obj(2, "", -1.2, 0)};
  DetectionEvalOptions o;
  EXPECT_EQ(evaluate_detections(d, t, o).overall.true_positives, 2u);
  o.assignment = AssignmentMethod::kGreedy;
  EXPECT_EQ(evaluate_detections(d, t, o).overall.true_positives, 1u);
}

TEST(Detection, UsesTheHorizontalDistanceByDefault) {
  // 5 m apart in depth only: the same object seen from a sonar that cannot tell depth.
  const std::vector<ObjectPoint> t = {obj(1, "", 0, 0, 0)};
  const std::vector<ObjectPoint> d = {obj(1, "", 0, 0, 5)};
  DetectionEvalOptions o;
  EXPECT_EQ(evaluate_detections(d, t, o).overall.true_positives, 1u);
  o.distance = DistanceMode::k3d;
  EXPECT_EQ(evaluate_detections(d, t, o).overall.true_positives, 0u);
}

TEST(Detection, DropsLowScoresAndSumsCountsOverFrames) {
  // Frame 0: the object and a detection of it. Frame 1: the object again, one weak detection (dropped by
  // min_score 0.5) and nothing else: TP 1, FN 1 over the two frames; without the score filter TP 2.
  std::vector<DetectionFrame> frames(2);
  frames[0].truth = {obj(1, "", 0, 0)};
  frames[0].detections = {obj(1, "", 0.2, 0, 0, 0.9)};
  frames[1].truth = {obj(1, "", 0, 0)};
  frames[1].detections = {obj(2, "", 0.1, 0, 0, 0.1)};
  DetectionEvalOptions o;
  o.min_score = 0.5;
  const DetectionResult r = evaluate_detections(frames, o);
  EXPECT_EQ(r.frames, 2u);
  EXPECT_EQ(r.overall.truths, 2u);
  EXPECT_EQ(r.overall.detections, 1u);
  EXPECT_EQ(r.overall.true_positives, 1u);
  EXPECT_EQ(r.overall.false_negatives, 1u);
  o.min_score = -std::numeric_limits<double>::infinity();
  EXPECT_EQ(evaluate_detections(frames, o).overall.true_positives, 2u);
}

TEST(Detection, LeavesUndefinedRatiosUndefined) {
  const DetectionResult r = evaluate_detections(std::vector<ObjectPoint>{}, std::vector<ObjectPoint>{}, {});
  EXPECT_TRUE(std::isnan(r.overall.precision()));
  EXPECT_TRUE(std::isnan(r.overall.recall()));
  EXPECT_TRUE(std::isnan(r.false_alarms_per_km2));  // no area given
  const auto j = r.to_json();
  EXPECT_TRUE(j["overall"]["precision"].is_null());
  EXPECT_NE(r.brief().find("detection.precision"), std::string::npos);
}

}  // namespace
}  // namespace auvkit::eval
