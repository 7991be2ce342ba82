// The error model every navigation sensor shares, for one scalar channel (a depth, a beam velocity, one
// gyro axis), so the docs (docs/sim/nav-sensors.md) state it once:
//
//   y = (1 + s) x + b0 + b(t) + n + o
//
//   x      the true value
//   s      scale factor error (dimensionless: 0.002 = 0.2 %)
//   b0     a fixed bias
//   b(t)   a first-order Gauss-Markov bias (sim::GaussMarkov): stationary sigma, correlation time tau;
//          tau <= 0 makes it a random constant drawn once (turn-on bias)
//   n      white noise, N(0, noise_stddev^2) per sample
//   o      an outlier: with probability p per sample, +-M (random sign), else 0
//
// Dropouts (a whole sample lost with probability p) are per sensor, not per channel: see dropped().
#pragma once

#include <string>

#include "sim/config.h"
#include "sim/random.h"

namespace auvkit::sim::nav {

struct ErrorModelOptions {
  double noise_stddev = 0.0;
  double bias = 0.0;          // b0
  double bias_stddev = 0.0;   // sigma of b(t)
  double bias_tau_s = 0.0;    // tau of b(t); <= 0: a constant
  double scale_factor = 0.0;  // s
  double outlier_probability = 0.0;
  double outlier_magnitude = 0.0;  // M
};

// Reads the keys <prefix>noise_stddev<suffix>, <prefix>bias<suffix>, <prefix>bias_stddev<suffix>,
// <prefix>bias_tau_s, <prefix>scale_factor, <prefix>outlier_probability, <prefix>outlier_magnitude<suffix>.
// Values with `suffix` are in the user's unit and multiplied by `to_si` (deg -> rad: pi / 180); `defaults`
// are in SI. scale_factor and the outlier keys are read only when `with_scale` / `with_outliers`.
ErrorModelOptions read_error_model(Config& c, const std::string& prefix, const std::string& suffix,
                                   double to_si, const ErrorModelOptions& defaults, bool with_scale = true,
                                   bool with_outliers = true);

class ScalarError {
 public:
  ScalarError() = default;
  explicit ScalarError(const ErrorModelOptions& options)
      : options_(options), drift_(options.bias_stddev, options.bias_tau_s) {}

  // The measured value of `truth` at time t_s (non-decreasing). Draws, in this order: the bias, the
  // noise, the outlier test and, for an outlier, its sign; so equal seeds give equal values.
  double apply(double truth, double t_s, Rng& rng);
  // The one-sigma error a consumer should assume: sqrt(noise^2 + bias_stddev^2) (not b0, not outliers).
  double stddev() const;
  const ErrorModelOptions& options() const { return options_; }

 private:
  ErrorModelOptions options_;
  GaussMarkov drift_;
};

// Whether this sample is lost (probability p). Always draws one number.
inline bool dropped(Rng& rng, double probability) { return rng.uniform() < probability; }

// The random sign of an outlier.
inline double random_sign(Rng& rng) { return rng.uniform() < 0.5 ? -1.0 : 1.0; }

// Shared rules for reading probabilities and standard deviations.
inline constexpr NumberRule kProbability{.min = 0.0, .max = 1.0};
inline constexpr NumberRule kNonNegative{.min = 0.0};
inline constexpr NumberRule kPositive{.min = 0.0, .min_exclusive = true};

}  // namespace auvkit::sim::nav
