#include "eval/report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

namespace auvkit::eval {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::string format_rows(const std::vector<MetricRow>& rows) {
  std::size_t metric_width = 0, value_width = 0;
  for (const MetricRow& r : rows) {
    metric_width = std::max(metric_width, r.metric.size());
    value_width = std::max(value_width, r.value.size());
  }
  std::string out;
  for (const MetricRow& r : rows) {
    std::string line = r.metric;
    line.append(metric_width - r.metric.size() + 2, ' ');
    // Values are right-aligned so that decimal columns roughly line up.
    line.append(value_width - r.value.size(), ' ');
    line += r.value;
    if (!r.unit.empty()) line += ' ' + r.unit;
    out += line + '\n';
  }
  return out;
}

std::string format_value(double value) {
  if (std::isnan(value)) return "n/a";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", value);
  return buf;
}

std::string format_count(std::size_t count) { return std::to_string(count); }

MetricRow row(std::string metric, double value, std::string unit) {
  return {std::move(metric), format_value(value), std::move(unit)};
}

MetricRow count_row(std::string metric, std::size_t count) {
  return {std::move(metric), format_count(count), {}};
}

nlohmann::ordered_json json_number(double value) {
  if (!std::isfinite(value)) return nullptr;
  return value;
}

nlohmann::ordered_json json_vector(const Eigen::Vector3d& v) {
  return nlohmann::ordered_json::array({json_number(v.x()), json_number(v.y()), json_number(v.z())});
}

double ratio(double numerator, double denominator) {
  if (denominator == 0.0) return numerator == 0.0 ? kNaN : numerator / denominator;
  return numerator / denominator;
}

ErrorStats ErrorStats::of(std::span<const double> errors) {
  ErrorStats s;
  s.count = errors.size();
  if (errors.empty()) {
    s.rmse = s.mean = s.median = s.stddev = s.min = s.max = kNaN;
    return s;
  }
  const double n = static_cast<double>(errors.size());
  double sum = 0.0, sum_sq = 0.0;
  s.min = errors[0];
  s.max = errors[0];
  for (double e : errors) {
    sum += e;
    sum_sq += e * e;
    s.min = std::min(s.min, e);
    s.max = std::max(s.max, e);
  }
  s.mean = sum / n;
  s.rmse = std::sqrt(sum_sq / n);
  // Two-pass variance: sum_sq / n - mean^2 cancels catastrophically for large, tight errors.
  double var = 0.0;
  for (double e : errors) var += (e - s.mean) * (e - s.mean);
  s.stddev = std::sqrt(var / n);
  std::vector<double> sorted(errors.begin(), errors.end());
  const std::size_t mid = sorted.size() / 2;
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid), sorted.end());
  s.median = sorted[mid];
  if (sorted.size() % 2 == 0) {
    // The lower middle is the largest of the elements before mid.
    const double lower = *std::max_element(sorted.begin(), sorted.begin() + static_cast<std::ptrdiff_t>(mid));
    s.median = 0.5 * (lower + s.median);
  }
  return s;
}

void ErrorStats::append_rows(std::vector<MetricRow>& rows, const std::string& prefix, const std::string& unit,
                             bool with_min) const {
  rows.push_back(row(prefix + ".rmse", rmse, unit));
  rows.push_back(row(prefix + ".mean", mean, unit));
  rows.push_back(row(prefix + ".median", median, unit));
  rows.push_back(row(prefix + ".std", stddev, unit));
  if (with_min) rows.push_back(row(prefix + ".min", min, unit));
  rows.push_back(row(prefix + ".max", max, unit));
}

nlohmann::ordered_json ErrorStats::to_json() const {
  nlohmann::ordered_json j;
  j["count"] = count;
  j["rmse"] = json_number(rmse);
  j["mean"] = json_number(mean);
  j["median"] = json_number(median);
  j["std"] = json_number(stddev);
  j["min"] = json_number(min);
  j["max"] = json_number(max);
  return j;
}

}  // namespace auvkit::eval
