// Detection accuracy: detections (world positions from /detect/*) against true objects (/truth/objects).
//
// A detection matches a true object when their distance d <= r (matching_radius_m), each used at most once:
// the Hungarian assignment finds the largest such one-to-one matching, and among those the one with the
// smallest total distance (greedy: closest pairs first, as an option). Then
//   TP = matched pairs,  FP = detections - TP,  FN = truths - TP
//   precision P = TP / (TP + FP),   recall R = TP / (TP + FN)
//   F1 = 2 P R / (P + R) = 2 TP / (2 TP + FP + FN)
//   false alarms per km^2 = FP / (A / 10^6)  for a surveyed area A in m^2 (the area the sensor covered)
//   localization error = ErrorStats of d over the matches, and the mean offset (detection - truth), which
//   shows a navigation or mounting bias.
// 0/0 is undefined (NaN, null in JSON).
//
// "overall" matches regardless of class. Per class C, only detections of class C and truths of class C
// are matched with each other; recall_any_class is the fraction of class-C truths matched by the overall,
// class-agnostic matching (meaningful when the detector does not classify).
//
// Frames: a true object can be matched once per frame. Evaluate either one deduplicated set (one frame:
// the objects a survey found), or per sensor frame (each frame's detections against the true objects seen
// in that frame, from /truth/seen/...), with counts summed over frames.
#pragma once

#include <cstdint>
#include <limits>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

#include "eval/assignment.h"
#include "eval/points.h"
#include "eval/report.h"

namespace auvkit::eval {

struct DetectionEvalOptions {
  double matching_radius_m = 2.0;
  AssignmentMethod assignment = AssignmentMethod::kHungarian;
  DistanceMode distance = DistanceMode::kHorizontal;
  // Detections with score < min_score are discarded first.
  double min_score = -std::numeric_limits<double>::infinity();
  bool per_class = true;
  // Surveyed area in m^2 for the false-alarm rate; NaN when unknown.
  double surveyed_area_m2 = std::numeric_limits<double>::quiet_NaN();
  void validate() const;  // throws core::UsageError naming field, value and rule
};

struct DetectionFrame {
  uint64_t stamp_ns = 0;
  std::vector<ObjectPoint> detections;
  std::vector<ObjectPoint> truth;
};

struct DetectionCounts {
  std::size_t truths = 0;
  std::size_t detections = 0;
  std::size_t true_positives = 0;
  std::size_t false_positives = 0;
  std::size_t false_negatives = 0;
  double precision() const;
  double recall() const;
  double f1() const;
  nlohmann::ordered_json to_json() const;
};

struct DetectionMatch {
  std::size_t frame = 0;
  std::size_t detection =
      0;                  // index into the frame's detections (after the score filter: the original index)
  std::size_t truth = 0;  // index into the frame's truth
  double distance_m = 0.0;
};

struct ClassDetectionResult {
  std::string class_name;
  DetectionCounts counts;
  double recall_any_class = 0.0;
  ErrorStats localization_m;
};

struct DetectionResult {
  DetectionEvalOptions options;
  std::size_t frames = 0;
  DetectionCounts overall;
  ErrorStats localization_m;
  Eigen::Vector3d mean_offset_m = Eigen::Vector3d::Zero();  // mean (detection - truth) over matches
  double false_alarms_per_km2 = std::numeric_limits<double>::quiet_NaN();
  std::vector<ClassDetectionResult> classes;  // sorted by name
  std::vector<DetectionMatch> matches;        // overall matching (not in to_json())

  std::vector<MetricRow> rows() const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

DetectionResult evaluate_detections(std::span<const DetectionFrame> frames,
                                    const DetectionEvalOptions& options = {});
// One frame: a deduplicated set of detections against all true objects.
DetectionResult evaluate_detections(std::span<const ObjectPoint> detections,
                                    std::span<const ObjectPoint> truth,
                                    const DetectionEvalOptions& options = {});

}  // namespace auvkit::eval
