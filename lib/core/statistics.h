// Distribution functions the gates and outlier tests share (tracking, PCM, GNC).
#pragma once

namespace auvkit::core {

// The chi-square distribution with `dof` degrees of freedom (dof >= 1): P(X <= x), through the
// regularised lower incomplete gamma function P(dof/2, x/2) (series below the mean, continued
// fraction above it; Numerical Recipes, 3rd ed., section 6.2). Accurate to about 1e-14.
double chi_square_cdf(double x, int dof);

// x with chi_square_cdf(x, dof) = p, for p in (0, 1), by bisection on the monotone CDF.
// Throws core::UsageError for p outside (0, 1) or dof < 1.
double chi_square_quantile(double p, int dof);

}  // namespace auvkit::core
