// What every metric result shares: summary statistics of a list of errors, table rows for the human
// report, and the JSON conventions of `auv-eval --json`.
//
// Each result type of this module has
//   std::vector<MetricRow> rows() const;      one row per figure, in a fixed order
//   std::string brief() const;                 format_rows(rows()): the aligned table auv-eval prints
//   nlohmann::ordered_json to_json() const;    the same figures, nested, for --json
// Undefined figures (a precision with no detections, the RMSE of nothing) are NaN in C++, "n/a" in the
// table and null in JSON.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace auvkit::eval {

// One line of the human-readable table: "ate.translation.rmse   0.132   m".
struct MetricRow {
  std::string metric;
  std::string value;
  std::string unit;
};

// The rows of any result that defines append_rows(): every result's rows() is this one call.
template <class Result>
std::vector<MetricRow> rows_of(const Result& result) {
  std::vector<MetricRow> rows;
  result.append_rows(rows);
  return rows;
}

// Rows as aligned text, one per line, each ending in '\n'.
std::string format_rows(const std::vector<MetricRow>& rows);

// Value formatting for rows: 6 significant digits, "n/a" for NaN; integers in full.
std::string format_value(double value);
std::string format_count(std::size_t count);
MetricRow row(std::string metric, double value, std::string unit = {});
MetricRow count_row(std::string metric, std::size_t count);

// A double for JSON: NaN and infinities become null.
nlohmann::ordered_json json_number(double value);
nlohmann::ordered_json json_vector(const Eigen::Vector3d& v);

// Summary statistics of n errors e_i (or absolute errors; the caller decides the sign):
//   rmse   = sqrt( (1/n) sum e_i^2 )
//   mean   = (1/n) sum e_i
//   median = middle value of the sorted e_i (mean of the two middle values when n is even)
//   stddev = sqrt( (1/n) sum (e_i - mean)^2 )      (population standard deviation)
//   min, max over the e_i
// Every field is NaN when n = 0.
struct ErrorStats {
  std::size_t count = 0;
  double rmse = 0.0;
  double mean = 0.0;
  double median = 0.0;
  double stddev = 0.0;
  double min = 0.0;
  double max = 0.0;

  static ErrorStats of(std::span<const double> errors);

  // Rows "<prefix>.rmse", ".mean", ".median", ".std", ".max" (".min" too when with_min).
  void append_rows(std::vector<MetricRow>& rows, const std::string& prefix, const std::string& unit,
                   bool with_min = false) const;
  nlohmann::ordered_json to_json() const;
};

// 0/0 is NaN; otherwise numerator / denominator.
double ratio(double numerator, double denominator);

}  // namespace auvkit::eval
