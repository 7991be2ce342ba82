// Seeded random numbers for the simulator: the same seed gives the same numbers on every run and build.
//
// Generator: xoshiro256** (Blackman and Vigna, "Scrambled linear pseudorandom number generators", 2021),
// seeded through SplitMix64. Doubles are made from the top 53 bits, normals by the Box-Muller transform,
// here rather than with <random>'s distributions, whose algorithms the C++ standard leaves to each library.
//
// Streams: Rng::stream(seed, "sonar/fls") derives an independent generator from the scenario seed and a
// name (FNV-1a of the name mixed into the seed), so adding a sensor to a scenario does not change the
// noise of the others.
#pragma once

#include <array>
#include <cstdint>
#include <string_view>

namespace auvkit::sim {

class Rng {
 public:
  explicit Rng(uint64_t seed = 1);
  static Rng stream(uint64_t seed, std::string_view name);

  uint64_t next_u64();
  // [0, 1).
  double uniform();
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Standard normal N(0, 1) (Box-Muller; the second value of each pair is kept for the next call).
  double normal();
  double normal(double mean, double stddev) { return mean + stddev * normal(); }
  // Exponential with mean 1 (the intensity of fully developed speckle: Rayleigh amplitude squared).
  double exponential();
  bool bernoulli(double p) { return uniform() < p; }
  // [0, n) for n > 0.
  uint64_t below(uint64_t n);

 private:
  std::array<uint64_t, 4> s_{};
  double spare_normal_ = 0.0;
  bool has_spare_ = false;
};

// A first-order Gauss-Markov process (a drifting bias): b' = -b / tau + w, stationary stddev `sigma`,
// correlation time `tau_s`; tau_s <= 0 makes it a constant bias drawn once. Exact discretisation:
//   b(t + dt) = phi b(t) + sigma sqrt(1 - phi^2) n,  phi = exp(-dt / tau).
class GaussMarkov {
 public:
  GaussMarkov() = default;
  GaussMarkov(double sigma, double tau_s) : sigma_(sigma), tau_s_(tau_s) {}
  // The value at time t_s (non-decreasing across calls); draws the initial value on the first call.
  double at(double t_s, Rng& rng);

 private:
  double sigma_ = 0.0;
  double tau_s_ = 0.0;
  double value_ = 0.0;
  double last_t_s_ = 0.0;
  bool started_ = false;
};

}  // namespace auvkit::sim
