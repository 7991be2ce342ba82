#include "eval/detection.h"

#include <cmath>
#include <map>
#include <set>

#include "core/error.h"

namespace auvkit::eval {

namespace {

struct Accumulator {
  DetectionCounts counts;
  std::vector<double> distances;
};

// Matches one frame's detections (indices det_idx) to its truths (truth_idx) and returns
// (detection index, truth index, distance) triples in the original indexing.
std::vector<DetectionMatch> match_subset(const DetectionFrame& f, const std::vector<std::size_t>& det_idx,
                                         const std::vector<std::size_t>& truth_idx,
                                         const DetectionEvalOptions& o) {
  std::vector<Eigen::Vector3d> d, t;
  for (std::size_t i : det_idx) d.push_back(f.detections[i].position_m);
  for (std::size_t j : truth_idx) t.push_back(f.truth[j].position_m);
  const std::vector<AssignmentEdge> edges = pairs_within(d, t, o.matching_radius_m, o.distance);
  const Assignment a =
      solve_sparse_assignment(static_cast<int>(d.size()), static_cast<int>(t.size()), edges, o.assignment);
  std::vector<DetectionMatch> out;
  for (std::size_t i = 0; i < d.size(); ++i) {
    const int j = a.col_of_row[i];
    if (j == kUnassigned) continue;
    out.push_back({0, det_idx[i], truth_idx[static_cast<std::size_t>(j)],
                   point_distance(d[i], t[static_cast<std::size_t>(j)], o.distance)});
  }
  return out;
}

void add(Accumulator& acc, std::size_t detections, std::size_t truths, const std::vector<DetectionMatch>& m) {
  acc.counts.detections += detections;
  acc.counts.truths += truths;
  acc.counts.true_positives += m.size();
  acc.counts.false_positives += detections - m.size();
  acc.counts.false_negatives += truths - m.size();
  for (const DetectionMatch& x : m) acc.distances.push_back(x.distance_m);
}

}  // namespace

void DetectionEvalOptions::validate() const {
  if (!(matching_radius_m > 0.0) || !std::isfinite(matching_radius_m)) {
    throw core::UsageError("eval.detection.matching_radius_m = " + format_value(matching_radius_m) +
                           ", must be > 0 and finite");
  }
  if (!std::isnan(surveyed_area_m2) && !(surveyed_area_m2 > 0.0)) {
    throw core::UsageError("eval.detection.surveyed_area_m2 = " + format_value(surveyed_area_m2) +
                           ", must be > 0 (or unset)");
  }
  if (std::isnan(min_score)) throw core::UsageError("eval.detection.min_score = nan, must be a number");
}

double DetectionCounts::precision() const {
  return ratio(static_cast<double>(true_positives), static_cast<double>(true_positives + false_positives));
}

double DetectionCounts::recall() const {
  return ratio(static_cast<double>(true_positives), static_cast<double>(true_positives + false_negatives));
}

double DetectionCounts::f1() const {
  return ratio(2.0 * static_cast<double>(true_positives),
               static_cast<double>(2 * true_positives + false_positives + false_negatives));
}

nlohmann::ordered_json DetectionCounts::to_json() const {
  nlohmann::ordered_json j;
  j["truths"] = truths;
  j["detections"] = detections;
  j["true_positives"] = true_positives;
  j["false_positives"] = false_positives;
  j["false_negatives"] = false_negatives;
  j["precision"] = json_number(precision());
  j["recall"] = json_number(recall());
  j["f1"] = json_number(f1());
  return j;
}

DetectionResult evaluate_detections(std::span<const DetectionFrame> frames, const DetectionEvalOptions& o) {
  o.validate();
  DetectionResult r;
  r.options = o;
  r.frames = frames.size();
  Accumulator overall;
  std::map<std::string, Accumulator> per_class;
  std::map<std::string, std::size_t> found_any;  // class-C truths matched by the overall matching
  Eigen::Vector3d offset_sum = Eigen::Vector3d::Zero();

  for (std::size_t fi = 0; fi < frames.size(); ++fi) {
    const DetectionFrame& f = frames[fi];
    std::vector<std::size_t> det_idx, truth_idx;
    for (std::size_t i = 0; i < f.detections.size(); ++i) {
      if (f.detections[i].score >= o.min_score) det_idx.push_back(i);
    }
    for (std::size_t j = 0; j < f.truth.size(); ++j) truth_idx.push_back(j);

    std::vector<DetectionMatch> m = match_subset(f, det_idx, truth_idx, o);
    add(overall, det_idx.size(), truth_idx.size(), m);
    for (DetectionMatch& x : m) {
      x.frame = fi;
      offset_sum += f.detections[x.detection].position_m - f.truth[x.truth].position_m;
      ++found_any[f.truth[x.truth].class_name];
      r.matches.push_back(x);
    }
    if (!o.per_class) continue;
    std::set<std::string> names;
    for (std::size_t i : det_idx) names.insert(f.detections[i].class_name);
    for (const ObjectPoint& t : f.truth) names.insert(t.class_name);
    for (const std::string& c : names) {
      std::vector<std::size_t> dc, tc;
      for (std::size_t i : det_idx) {
        if (f.detections[i].class_name == c) dc.push_back(i);
      }
      for (std::size_t j : truth_idx) {
        if (f.truth[j].class_name == c) tc.push_back(j);
      }
      add(per_class[c], dc.size(), tc.size(), match_subset(f, dc, tc, o));
    }
  }

  r.overall = overall.counts;
  r.localization_m = ErrorStats::of(overall.distances);
  if (!r.matches.empty())
    r.mean_offset_m = offset_sum / static_cast<double>(r.matches.size());
  else
    r.mean_offset_m.setConstant(std::numeric_limits<double>::quiet_NaN());
  if (!std::isnan(o.surveyed_area_m2)) {
    r.false_alarms_per_km2 = static_cast<double>(r.overall.false_positives) / (o.surveyed_area_m2 * 1e-6);
  }
  for (const auto& [name, acc] : per_class) {
    ClassDetectionResult c;
    c.class_name = name;
    c.counts = acc.counts;
    c.localization_m = ErrorStats::of(acc.distances);
    c.recall_any_class = ratio(static_cast<double>(found_any[name]), static_cast<double>(acc.counts.truths));
    r.classes.push_back(std::move(c));
  }
  return r;
}

DetectionResult evaluate_detections(std::span<const ObjectPoint> detections,
                                    std::span<const ObjectPoint> truth, const DetectionEvalOptions& options) {
  DetectionFrame f;
  f.detections.assign(detections.begin(), detections.end());
  f.truth.assign(truth.begin(), truth.end());
  return evaluate_detections(std::span<const DetectionFrame>(&f, 1), options);
}

std::vector<MetricRow> DetectionResult::rows() const {
  std::vector<MetricRow> rows;
  auto counts_rows = [&rows](const std::string& p, const DetectionCounts& c) {
    rows.push_back(count_row(p + ".truths", c.truths));
    rows.push_back(count_row(p + ".detections", c.detections));
    rows.push_back(count_row(p + ".true_positives", c.true_positives));
    rows.push_back(count_row(p + ".false_positives", c.false_positives));
    rows.push_back(count_row(p + ".false_negatives", c.false_negatives));
    rows.push_back(row(p + ".precision", c.precision()));
    rows.push_back(row(p + ".recall", c.recall()));
    rows.push_back(row(p + ".f1", c.f1()));
  };
  rows.push_back(row("detection.matching_radius", options.matching_radius_m, "m"));
  rows.push_back({"detection.assignment", to_string(options.assignment), {}});
  rows.push_back(count_row("detection.frames", frames));
  counts_rows("detection", overall);
  rows.push_back(row("detection.false_alarms_per_km2", false_alarms_per_km2, "1/km^2"));
  localization_m.append_rows(rows, "detection.localization", "m");
  rows.push_back({"detection.mean_offset",
                  format_value(mean_offset_m.x()) + " " + format_value(mean_offset_m.y()) + " " +
                      format_value(mean_offset_m.z()),
                  "m (N E D)"});
  for (const ClassDetectionResult& c : classes) {
    const std::string p = "detection[" + (c.class_name.empty() ? std::string("-") : c.class_name) + "]";
    counts_rows(p, c.counts);
    rows.push_back(row(p + ".recall_any_class", c.recall_any_class));
    rows.push_back(row(p + ".localization.rmse", c.localization_m.rmse, "m"));
  }
  return rows;
}

nlohmann::ordered_json DetectionResult::to_json() const {
  nlohmann::ordered_json j;
  j["matching_radius_m"] = options.matching_radius_m;
  j["assignment"] = to_string(options.assignment);
  j["distance"] = to_string(options.distance);
  j["frames"] = frames;
  j["overall"] = overall.to_json();
  j["false_alarms_per_km2"] = json_number(false_alarms_per_km2);
  j["surveyed_area_m2"] = json_number(options.surveyed_area_m2);
  j["localization_m"] = localization_m.to_json();
  j["mean_offset_m"] = json_vector(mean_offset_m);
  j["classes"] = nlohmann::ordered_json::array();
  for (const ClassDetectionResult& c : classes) {
    nlohmann::ordered_json cj;
    cj["class"] = c.class_name;
    cj["counts"] = c.counts.to_json();
    cj["recall_any_class"] = json_number(c.recall_any_class);
    cj["localization_m"] = c.localization_m.to_json();
    j["classes"].push_back(std::move(cj));
  }
  return j;
}

}  // namespace auvkit::eval
