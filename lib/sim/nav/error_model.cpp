#include "sim/nav/error_model.h"

#include <cmath>

namespace auvkit::sim::nav {

ErrorModelOptions read_error_model(Config& c, const std::string& prefix, const std::string& suffix,
                                   double to_si, const ErrorModelOptions& defaults, bool with_scale,
                                   bool with_outliers) {
  ErrorModelOptions o = defaults;
  auto scaled = [&](const std::string& key, double fallback_si, NumberRule rule) {
    return c.number(prefix + key + suffix, fallback_si / to_si, rule) * to_si;
  };
  o.noise_stddev = scaled("noise_stddev", defaults.noise_stddev, kNonNegative);
  o.bias = scaled("bias", defaults.bias, {});
  o.bias_stddev = scaled("bias_stddev", defaults.bias_stddev, kNonNegative);
  o.bias_tau_s = c.number(prefix + "bias_tau_s", defaults.bias_tau_s, kNonNegative);
  if (with_scale)
    o.scale_factor = c.number(prefix + "scale_factor", defaults.scale_factor, {.min = -0.5, .max = 0.5});
  if (with_outliers) {
    o.outlier_probability =
        c.number(prefix + "outlier_probability", defaults.outlier_probability, kProbability);
    o.outlier_magnitude = scaled("outlier_magnitude", defaults.outlier_magnitude, kNonNegative);
  }
  return o;
}

double ScalarError::apply(double truth, double t_s, Rng& rng) {
  const double drift = drift_.at(t_s, rng);
  const double noise = options_.noise_stddev * rng.normal();
  double outlier = 0.0;
  if (rng.uniform() < options_.outlier_probability) outlier = random_sign(rng) * options_.outlier_magnitude;
  return (1.0 + options_.scale_factor) * truth + options_.bias + drift + noise + outlier;
}

double ScalarError::stddev() const { return std::hypot(options_.noise_stddev, options_.bias_stddev); }

}  // namespace auvkit::sim::nav
