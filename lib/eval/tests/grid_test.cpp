#include "eval/grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace auvkit::eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

DepthGrid grid(std::size_t rows, std::size_t cols, std::vector<double> depth,
               std::vector<double> sigma = {}) {
  DepthGrid g;
  g.rows = rows;
  g.columns = cols;
  g.cell_size_x_m = 0.5;
  g.cell_size_y_m = 0.5;
  g.depth_m = std::move(depth);
  g.sigma_m = std::move(sigma);
  return g;
}

// The standard normal quantile, by bisection on Phi(x) = (1 + erf(x / sqrt 2)) / 2.
double normal_quantile(double p) {
  double lo = -10, hi = 10;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * (1.0 + std::erf(mid / std::sqrt(2.0))) < p ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// n cells of true depth 20 m whose errors are the Gaussian quantiles at (i + 0.5) / n times
// true_sigma, and whose stated sigma is stated_sigma: an exactly Gaussian error sample.
std::pair<DepthGrid, DepthGrid> gaussian_case(std::size_t n, double true_sigma, double stated_sigma) {
  std::vector<double> z_true(n, 20.0), z_est(n), sigma(n, stated_sigma);
  for (std::size_t i = 0; i < n; ++i) {
    z_est[i] = 20.0 + true_sigma * normal_quantile((static_cast<double>(i) + 0.5) / static_cast<double>(n));
  }
  return {grid(1, n, z_est, sigma), grid(1, n, z_true)};
}

TEST(GridOptions, DefaultsValidate) {
  EXPECT_NO_THROW(GridEvalOptions{}.validate());
  GridEvalOptions o;
  o.tolerance_1sigma = 1.5;
  EXPECT_THROW(o.validate(), core::UsageError);
}

TEST(Grid, ComputesErrorsOverValidCellsByHand) {
  // Truth 10 m everywhere but one cell without data; estimate 10.1, 9.8, 10.3, no data, 7 (where the
  // truth has none). Valid cells 0-2: e = 0.1, -0.2, 0.3.
  const DepthGrid truth = grid(1, 5, {10, 10, 10, 10, kNaN});
  const DepthGrid est = grid(1, 5, {10.1, 9.8, 10.3, kNaN, 7.0}, {0.2, 0.08, 3.0 / 35.0, 0.1, 0.1});
  GridEvalOptions o;
  o.min_cells = 3;
  const GridResult r = evaluate_grid(est, truth, o);
  EXPECT_EQ(r.cells, 5u);
  EXPECT_EQ(r.truth_cells, 4u);
  EXPECT_EQ(r.valid_cells, 3u);
  EXPECT_EQ(r.cells_without_truth, 1u);
  EXPECT_DOUBLE_EQ(r.coverage, 0.75);                         // 3 / 4
  EXPECT_NEAR(r.error_m.mean, 0.2 / 3.0, 1e-12);              // bias (0.1 - 0.2 + 0.3) / 3
  EXPECT_NEAR(r.error_m.rmse, std::sqrt(0.14 / 3.0), 1e-12);  // (0.01 + 0.04 + 0.09) / 3
  EXPECT_NEAR(r.abs_error_m.mean, 0.2, 1e-12);                // MAE (0.1 + 0.2 + 0.3) / 3
  EXPECT_NEAR(r.abs_error_m.max, 0.3, 1e-12);
  // z = e / sigma = 0.1 / 0.2, -0.2 / 0.08, 0.3 / (3/35) = 0.5, -2.5, 3.5 (away from the k boundaries,
  // where rounding would decide): |z| < 1 for one cell, < 2 for one, < 3 for two.
  EXPECT_EQ(r.sigma_cells, 3u);
  EXPECT_NEAR(r.fraction_within[0], 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.fraction_within[1], 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.fraction_within[2], 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(r.nees, (0.25 + 6.25 + 12.25) / 3.0, 1e-9);  // 6.25
  // Three cells: the tolerance widens to 3 sqrt(0.683 * 0.317 / 3) = 0.81, so 1/3 within 1 sigma is
  // still accepted, but 2/3 within 3 sigma is below 99.73 % - 3 sqrt(0.9973 * 0.0027 / 3) = 0.907.
  EXPECT_EQ(r.verdict, CalibrationVerdict::kOverConfident);
  EXPECT_NE(r.verdict_reason.find("3 sigma"), std::string::npos);
}

TEST(Grid, CallsAnExactlyGaussianErrorCalibrated) {
  const auto [est, truth] = gaussian_case(2000, 0.3, 0.3);
  const GridResult r = evaluate_grid(est, truth);
  EXPECT_NEAR(r.fraction_within[0], gaussian_fraction_within(1), 1e-3);
  EXPECT_NEAR(r.fraction_within[1], gaussian_fraction_within(2), 1e-3);
  EXPECT_NEAR(r.fraction_within[2], gaussian_fraction_within(3), 1e-3);
  EXPECT_NEAR(r.nees, 1.0, 0.02);
  EXPECT_NEAR(r.error_m.mean, 0.0, 1e-9);  // symmetric quantiles
  EXPECT_NEAR(r.error_m.rmse, 0.3, 0.01);
  EXPECT_EQ(r.verdict, CalibrationVerdict::kCalibrated) << r.verdict_reason;
}

TEST(Grid, CallsAHalvedSigmaOverConfidentAndADoubledOneUnderConfident) {
  // Stated sigma half the truth: |z| < 1 iff |Z| < 0.5, 38.3 %, far below 68.3 %; NEES = 4.
  const auto [est_small, truth_small] = gaussian_case(2000, 0.4, 0.2);
  const GridResult over = evaluate_grid(est_small, truth_small);
  EXPECT_EQ(over.verdict, CalibrationVerdict::kOverConfident);
  EXPECT_NEAR(over.fraction_within[0], gaussian_fraction_within(0.5), 1e-3);
  EXPECT_NEAR(over.nees, 4.0, 0.1);
  // Stated sigma twice the truth: |Z| < 2, 95.4 % within "1 sigma"; NEES = 1/4.
  const auto [est_big, truth_big] = gaussian_case(2000, 0.2, 0.4);
  const GridResult under = evaluate_grid(est_big, truth_big);
  EXPECT_EQ(under.verdict, CalibrationVerdict::kUnderConfident);
  EXPECT_NEAR(under.nees, 0.25, 0.01);
}

TEST(Grid, CallsHeavyTailsOverConfidentEvenWhenTheCoreIsRight) {
  // 3 % of the cells are 10 sigma off (outliers the stated sigma ignores): within 1 sigma stays near
  // 0.97 * 68.3 % = 66.2 % (inside the 5-point tolerance) but within 3 sigma drops to 96.7 % < 98.7 %.
  auto [est, truth] = gaussian_case(2000, 0.3, 0.3);
  for (std::size_t i = 0; i < 60; ++i) est.depth_m[i * 33] = 20.0 + 3.0;
  const GridResult r = evaluate_grid(est, truth);
  EXPECT_GT(r.fraction_within[0], gaussian_fraction_within(1) - 0.05);
  EXPECT_EQ(r.verdict, CalibrationVerdict::kOverConfident);
  EXPECT_NE(r.verdict_reason.find("3 sigma"), std::string::npos);
}

TEST(Grid, NeedsEnoughCellsWithSigmaForAVerdict) {
  const auto [est, truth] = gaussian_case(50, 0.3, 0.3);
  EXPECT_EQ(evaluate_grid(est, truth).verdict, CalibrationVerdict::kInsufficientData);
  DepthGrid no_sigma = est;
  no_sigma.sigma_m.clear();
  const GridResult r = evaluate_grid(no_sigma, truth);
  EXPECT_EQ(r.sigma_cells, 0u);
  EXPECT_TRUE(std::isnan(r.nees));
  EXPECT_EQ(r.to_json()["calibration"]["verdict"], "insufficient_data");
}

TEST(Grid, RefusesGridsThatDoNotLineUp) {
  const DepthGrid a = grid(2, 2, {1, 2, 3, 4});
  DepthGrid b = a;
  b.origin_y_m = 0.25;
  EXPECT_THROW(evaluate_grid(a, b), core::InputError);
  DepthGrid turned = a;
  turned.yaw_rad = 0.01;
  EXPECT_THROW(evaluate_grid(a, turned), core::InputError);
  turned.yaw_rad = 2.0 * 3.14159265358979323846;  // a full turn is no turn
  EXPECT_NO_THROW(evaluate_grid(a, turned));
  DepthGrid c = a;
  c.depth_m.pop_back();
  EXPECT_THROW(evaluate_grid(c, a), core::InputError);
}

}  // namespace
}  // namespace auvkit::eval
