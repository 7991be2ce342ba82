// Depth-grid accuracy: an estimated bathymetric grid (with its stated uncertainty) against the true seabed
// (/truth/seabed), on the same lattice (the caller resamples the truth onto the estimate's cells).
//
// Over the valid cells (both depths finite), with error e = z_est - z_true (depth positive down, so e > 0
// means the map is too deep):
//   bias = mean(e),  RMSE = sqrt(mean(e^2)),  MAE = mean(|e|),  max error = max |e|,  std, median
//   coverage = valid cells / cells with a true depth
// Uncertainty calibration, over the valid cells that also have a stated sigma > 0, with z = e / sigma:
//   f_k = fraction with |z| < k for k = 1, 2, 3, against a Gaussian's P(|Z| < k) = erf(k / sqrt 2)
//         = 68.27 %, 95.45 %, 99.73 %
//   NEES = mean(z^2) (the 1-D normalized estimation error squared; 1 when sigma is right). Were the cells
//         independent, N NEES ~ chi^2_N and NEES would lie in 1 +- 1.96 sqrt(2 / N) with 95 % probability
//         (reported as nees_interval_95); map errors are spatially correlated, so the verdict does not
//         use it.
// Verdict (over-confident first: it is the unsafe failure, a planner trusting depths that are wrong):
//   insufficient_data  fewer than min_cells cells with sigma
//   over_confident     f_1 < 68.27 % - t_1  or  f_3 < 99.73 % - t_3  (sigma too small, or tails it misses)
//   under_confident    f_1 > 68.27 % + t_1                           (sigma too large)
//   calibrated         otherwise
// with tolerances t_k = max(tolerance_k, 3 sqrt(P_k (1 - P_k) / N)): a fixed practical margin, widened to
// three binomial standard deviations for small N so that a calibrated map is not condemned by chance.
// Defaults t_1 = 5 points (for Gaussian errors: a stated sigma within about -9 % .. +11 % of the true
// spread passes), t_3 = 1 point.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "eval/report.h"

namespace auvkit::eval {

// A regular grid of depths laid out as a foxglove.Grid: row-major, cell (row, col) at index
// row * columns + col, columns along the grid's x axis and rows along its y axis, the corner of cell (0, 0)
// at (origin_x_m, origin_y_m) of the world (NED: x north, y east), the grid's axes turned by yaw_rad about
// the vertical. Cell (row, col) covers [col, col + 1) cell_size_x_m along x and [row, row + 1)
// cell_size_y_m along y.
struct DepthGrid {
  std::size_t rows = 0;
  std::size_t columns = 0;
  double origin_x_m = 0.0;
  double origin_y_m = 0.0;
  double yaw_rad = 0.0;
  double cell_size_x_m = 1.0;
  double cell_size_y_m = 1.0;
  std::vector<double> depth_m;  // rows * columns; NaN = no data
  std::vector<double> sigma_m;  // empty, or rows * columns; NaN or <= 0 = no stated uncertainty

  std::size_t index(std::size_t row, std::size_t col) const { return row * columns + col; }
};

enum class CalibrationVerdict { kInsufficientData, kCalibrated, kOverConfident, kUnderConfident };
// "insufficient_data", "calibrated", "over_confident", "under_confident".
std::string to_string(CalibrationVerdict verdict);

struct GridEvalOptions {
  double tolerance_1sigma = 0.05;  // t_1, as a fraction
  double tolerance_3sigma = 0.01;  // t_3
  std::size_t min_cells = 100;
  // Geometry must agree within this (origins, cell sizes; yaw within this over 1000 m), rows and columns
  // exactly.
  double geometry_tolerance_m = 1e-6;
  void validate() const;
};

struct GridResult {
  GridEvalOptions options;
  std::size_t cells = 0;                // rows * columns
  std::size_t truth_cells = 0;          // cells with a true depth
  std::size_t valid_cells = 0;          // both depths
  std::size_t cells_without_truth = 0;  // an estimated depth where the truth has none
  double coverage = 0.0;                // valid / truth cells
  ErrorStats error_m;                   // signed: mean = bias
  ErrorStats abs_error_m;               // mean = MAE, max = max error
  // Calibration.
  std::size_t sigma_cells = 0;
  double fraction_within[3] = {0, 0, 0};  // f_1, f_2, f_3
  double nees = 0.0;
  double nees_interval_95[2] = {0, 0};
  CalibrationVerdict verdict = CalibrationVerdict::kInsufficientData;
  std::string verdict_reason;

  std::vector<MetricRow> rows() const;
  std::string brief() const { return format_rows(rows()); }
  nlohmann::ordered_json to_json() const;
};

// Expected Gaussian fractions P(|Z| < k), k = 1, 2, 3.
double gaussian_fraction_within(double k);

// Throws core::InputError when the grids' geometry differs or an array has the wrong size.
GridResult evaluate_grid(const DepthGrid& estimate, const DepthGrid& truth,
                         const GridEvalOptions& options = {});

}  // namespace auvkit::eval
