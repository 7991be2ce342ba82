#include "core/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"

namespace auvkit::core {
namespace {

// Closed forms: dof 2 is the exponential distribution F(x) = 1 - exp(-x/2); dof 1 is erf(sqrt(x/2));
// dof 3 is erf(sqrt(x/2)) - sqrt(2x/pi) exp(-x/2).
TEST(ChiSquare, CdfMatchesClosedForms) {
  for (double x : {0.01, 0.5, 1.0, 3.0, 7.5, 16.0, 40.0}) {
    EXPECT_NEAR(chi_square_cdf(x, 2), 1.0 - std::exp(-x / 2), 1e-13) << x;
    EXPECT_NEAR(chi_square_cdf(x, 1), std::erf(std::sqrt(x / 2)), 1e-13) << x;
    EXPECT_NEAR(chi_square_cdf(x, 3),
                std::erf(std::sqrt(x / 2)) - std::sqrt(2 * x / std::numbers::pi) * std::exp(-x / 2), 1e-13)
        << x;
  }
}

// Table values (e.g. NIST/SEMATECH e-Handbook, upper critical values of the chi-square distribution).
TEST(ChiSquare, QuantilesMatchTables) {
  EXPECT_NEAR(chi_square_quantile(0.95, 1), 3.841, 1e-3);
  EXPECT_NEAR(chi_square_quantile(0.99, 2), 9.210, 1e-3);
  EXPECT_NEAR(chi_square_quantile(0.99, 3), 11.345, 1e-3);
  EXPECT_NEAR(chi_square_quantile(0.95, 6), 12.592, 1e-3);
  EXPECT_NEAR(chi_square_quantile(0.99, 6), 16.812, 1e-3);
  EXPECT_NEAR(chi_square_quantile(0.999, 10), 29.588, 1e-3);
  for (int dof : {1, 3, 6, 30}) {
    for (double p : {0.01, 0.5, 0.9, 0.999}) {
      EXPECT_NEAR(chi_square_cdf(chi_square_quantile(p, dof), dof), p, 1e-12);
    }
  }
}

TEST(ChiSquare, BadArgumentsAreRefused) {
  EXPECT_THROW(chi_square_quantile(1.0, 3), UsageError);
  EXPECT_THROW(chi_square_quantile(0.5, 0), UsageError);
  EXPECT_EQ(chi_square_cdf(-1.0, 3), 0.0);
}

}  // namespace
}  // namespace auvkit::core
