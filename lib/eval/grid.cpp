#include "eval/grid.h"

#include <cmath>
#include <limits>
#include <numbers>

#include "core/error.h"

namespace auvkit::eval {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void check_sizes(const DepthGrid& g, const char* which) {
  const std::size_t n = g.rows * g.columns;
  if (g.depth_m.size() != n) {
    throw core::InputError("", std::nullopt,
                           std::string("eval.grid: ") + which + " grid has " +
                               std::to_string(g.depth_m.size()) + " depths for " + std::to_string(g.rows) +
                               " x " + std::to_string(g.columns) + " cells");
  }
  if (!g.sigma_m.empty() && g.sigma_m.size() != n) {
    throw core::InputError("", std::nullopt,
                           std::string("eval.grid: ") + which + " grid has " +
                               std::to_string(g.sigma_m.size()) + " sigmas for " + std::to_string(n) +
                               " cells");
  }
}

}  // namespace

std::string to_string(CalibrationVerdict v) {
  switch (v) {
    case CalibrationVerdict::kInsufficientData:
      return "insufficient_data";
    case CalibrationVerdict::kCalibrated:
      return "calibrated";
    case CalibrationVerdict::kOverConfident:
      return "over_confident";
    case CalibrationVerdict::kUnderConfident:
      return "under_confident";
  }
  return "insufficient_data";
}

double gaussian_fraction_within(double k) { return std::erf(k / std::sqrt(2.0)); }

void GridEvalOptions::validate() const {
  auto fraction = [](const char* name, double v) {
    if (!(v >= 0.0 && v < 1.0)) {
      throw core::UsageError(std::string("eval.grid.") + name + " = " + format_value(v) +
                             ", must be in [0, 1)");
    }
  };
  fraction("tolerance_1sigma", tolerance_1sigma);
  fraction("tolerance_3sigma", tolerance_3sigma);
  if (min_cells == 0) throw core::UsageError("eval.grid.min_cells = 0, must be >= 1");
  if (!(geometry_tolerance_m >= 0.0)) {
    throw core::UsageError("eval.grid.geometry_tolerance_m = " + format_value(geometry_tolerance_m) +
                           ", must be >= 0");
  }
}

GridResult evaluate_grid(const DepthGrid& est, const DepthGrid& truth, const GridEvalOptions& o) {
  o.validate();
  check_sizes(est, "estimated");
  check_sizes(truth, "true");
  const double tol = o.geometry_tolerance_m;
  auto describe = [](const DepthGrid& g) {
    return std::to_string(g.rows) + " x " + std::to_string(g.columns) + " cells of " +
           format_value(g.cell_size_x_m) + " x " + format_value(g.cell_size_y_m) + " m at (" +
           format_value(g.origin_x_m) + ", " + format_value(g.origin_y_m) + ") yaw " +
           format_value(g.yaw_rad);
  };
  if (est.rows != truth.rows || est.columns != truth.columns ||
      std::abs(est.origin_x_m - truth.origin_x_m) > tol ||
      std::abs(est.origin_y_m - truth.origin_y_m) > tol ||
      std::abs(est.cell_size_x_m - truth.cell_size_x_m) > tol ||
      std::abs(est.cell_size_y_m - truth.cell_size_y_m) > tol ||
      std::abs(std::remainder(est.yaw_rad - truth.yaw_rad, 2.0 * std::numbers::pi)) > tol / 1000.0) {
    throw core::InputError("", std::nullopt,
                           "eval.grid: the grids differ: estimate " + describe(est) + ", truth " +
                               describe(truth) + "; resample the truth onto the estimate's cells");
  }
  GridResult r;
  r.options = o;
  r.cells = est.rows * est.columns;
  std::vector<double> e, abs_e;
  std::size_t within[3] = {0, 0, 0};
  double z2_sum = 0.0;
  for (std::size_t i = 0; i < r.cells; ++i) {
    const double zt = truth.depth_m[i], ze = est.depth_m[i];
    const bool has_truth = std::isfinite(zt), has_est = std::isfinite(ze);
    r.truth_cells += has_truth;
    if (has_est && !has_truth) ++r.cells_without_truth;
    if (!has_truth || !has_est) continue;
    const double err = ze - zt;
    e.push_back(err);
    abs_e.push_back(std::abs(err));
    if (est.sigma_m.empty()) continue;
    const double s = est.sigma_m[i];
    if (!std::isfinite(s) || !(s > 0.0)) continue;
    ++r.sigma_cells;
    const double z = std::abs(err) / s;
    for (int k = 0; k < 3; ++k) within[k] += z < static_cast<double>(k + 1);
    z2_sum += z * z;
  }
  r.valid_cells = e.size();
  r.coverage = ratio(static_cast<double>(r.valid_cells), static_cast<double>(r.truth_cells));
  r.error_m = ErrorStats::of(e);
  r.abs_error_m = ErrorStats::of(abs_e);

  const double n = static_cast<double>(r.sigma_cells);
  if (r.sigma_cells == 0) {
    for (double& f : r.fraction_within) f = kNaN;
    r.nees = kNaN;
    r.nees_interval_95[0] = r.nees_interval_95[1] = kNaN;
  } else {
    for (int k = 0; k < 3; ++k) r.fraction_within[k] = static_cast<double>(within[k]) / n;
    r.nees = z2_sum / n;
    const double half = 1.96 * std::sqrt(2.0 / n);
    r.nees_interval_95[0] = std::max(0.0, 1.0 - half);
    r.nees_interval_95[1] = 1.0 + half;
  }

  const double p1 = gaussian_fraction_within(1.0), p3 = gaussian_fraction_within(3.0);
  if (r.sigma_cells < o.min_cells) {
    r.verdict = CalibrationVerdict::kInsufficientData;
    r.verdict_reason =
        std::to_string(r.sigma_cells) + " cells with sigma, need " + std::to_string(o.min_cells);
    return r;
  }
  const double t1 = std::max(o.tolerance_1sigma, 3.0 * std::sqrt(p1 * (1.0 - p1) / n));
  const double t3 = std::max(o.tolerance_3sigma, 3.0 * std::sqrt(p3 * (1.0 - p3) / n));
  const double f1 = r.fraction_within[0], f3 = r.fraction_within[2];
  auto pct = [](double f) { return format_value(100.0 * f) + " %"; };
  if (f1 < p1 - t1) {
    r.verdict = CalibrationVerdict::kOverConfident;
    r.verdict_reason = "within 1 sigma " + pct(f1) + " < " + pct(p1 - t1);
  } else if (f3 < p3 - t3) {
    r.verdict = CalibrationVerdict::kOverConfident;
    r.verdict_reason = "within 3 sigma " + pct(f3) + " < " + pct(p3 - t3);
  } else if (f1 > p1 + t1) {
    r.verdict = CalibrationVerdict::kUnderConfident;
    r.verdict_reason = "within 1 sigma " + pct(f1) + " > " + pct(p1 + t1);
  } else {
    r.verdict = CalibrationVerdict::kCalibrated;
    r.verdict_reason = "within 1 sigma " + pct(f1) + ", within 3 sigma " + pct(f3);
  }
  return r;
}

std::vector<MetricRow> GridResult::rows() const {
  std::vector<MetricRow> rows;
  rows.push_back(count_row("grid.cells", cells));
  rows.push_back(count_row("grid.truth_cells", truth_cells));
  rows.push_back(count_row("grid.valid_cells", valid_cells));
  rows.push_back(count_row("grid.cells_without_truth", cells_without_truth));
  rows.push_back(row("grid.coverage", coverage));
  rows.push_back(row("grid.bias", error_m.mean, "m"));
  rows.push_back(row("grid.rmse", error_m.rmse, "m"));
  rows.push_back(row("grid.mae", abs_error_m.mean, "m"));
  rows.push_back(row("grid.median_abs_error", abs_error_m.median, "m"));
  rows.push_back(row("grid.std", error_m.stddev, "m"));
  rows.push_back(row("grid.max_error", abs_error_m.max, "m"));
  rows.push_back(count_row("grid.sigma_cells", sigma_cells));
  for (int k = 0; k < 3; ++k) {
    const std::string name = "grid.within_" + std::to_string(k + 1) + "sigma";
    rows.push_back(row(name, 100.0 * fraction_within[k], "%"));
    rows.push_back(row(name + ".expected", 100.0 * gaussian_fraction_within(k + 1.0), "%"));
  }
  rows.push_back(row("grid.nees", nees));
  rows.push_back({"grid.calibration", to_string(verdict), "(" + verdict_reason + ")"});
  return rows;
}

nlohmann::ordered_json GridResult::to_json() const {
  nlohmann::ordered_json j;
  j["cells"] = cells;
  j["truth_cells"] = truth_cells;
  j["valid_cells"] = valid_cells;
  j["cells_without_truth"] = cells_without_truth;
  j["coverage"] = json_number(coverage);
  j["bias_m"] = json_number(error_m.mean);
  j["rmse_m"] = json_number(error_m.rmse);
  j["mae_m"] = json_number(abs_error_m.mean);
  j["max_error_m"] = json_number(abs_error_m.max);
  j["error_m"] = error_m.to_json();
  j["abs_error_m"] = abs_error_m.to_json();
  nlohmann::ordered_json c;
  c["cells"] = sigma_cells;
  c["within_sigma"] = {json_number(fraction_within[0]), json_number(fraction_within[1]),
                       json_number(fraction_within[2])};
  c["expected"] = {gaussian_fraction_within(1), gaussian_fraction_within(2), gaussian_fraction_within(3)};
  c["nees"] = json_number(nees);
  c["nees_interval_95"] = {json_number(nees_interval_95[0]), json_number(nees_interval_95[1])};
  c["verdict"] = to_string(verdict);
  c["reason"] = verdict_reason;
  c["tolerance_1sigma"] = options.tolerance_1sigma;
  c["tolerance_3sigma"] = options.tolerance_3sigma;
  c["min_cells"] = options.min_cells;
  j["calibration"] = std::move(c);
  return j;
}

}  // namespace auvkit::eval
