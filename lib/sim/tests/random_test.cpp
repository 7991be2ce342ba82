#include "sim/random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace auvkit::sim {
namespace {

TEST(Rng, SameSeedSameSequenceDifferentSeedDifferent) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const uint64_t x = a.next_u64();
    EXPECT_EQ(x, b.next_u64());
    EXPECT_NE(x, c.next_u64());
  }
}

TEST(Rng, StreamsAreIndependentOfEachOther) {
  Rng fls = Rng::stream(7, "sonar/fls");
  Rng sss = Rng::stream(7, "sonar/sss");
  Rng fls_again = Rng::stream(7, "sonar/fls");
  int equal = 0;
  for (int i = 0; i < 1000; ++i) {
    const uint64_t x = fls.next_u64();
    EXPECT_EQ(x, fls_again.next_u64());
    equal += x == sss.next_u64();
  }
  EXPECT_EQ(equal, 0);
}

TEST(Rng, UniformNormalAndExponentialHaveTheirMoments) {
  Rng rng(1);
  const int n = 200000;
  double su = 0, snormal = 0, snormal2 = 0, sexp = 0;
  for (int i = 0; i < n; ++i) {
    const double u = rng.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    su += u;
    const double z = rng.normal();
    snormal += z;
    snormal2 += z * z;
    sexp += rng.exponential();
  }
  // Standard errors: uniform mean 0.29/sqrt(n) = 6.5e-4, normal mean 2.2e-3, variance 3.2e-3, exp mean 2.2e-3.
  EXPECT_NEAR(su / n, 0.5, 4e-3);
  EXPECT_NEAR(snormal / n, 0.0, 1.2e-2);
  EXPECT_NEAR(snormal2 / n, 1.0, 1.6e-2);
  EXPECT_NEAR(sexp / n, 1.0, 1.2e-2);
}

TEST(Rng, BelowStaysInRangeAndHitsEveryValue) {
  Rng rng(3);
  std::vector<int> counts(7, 0);
  for (int i = 0; i < 7000; ++i) {
    const uint64_t k = rng.below(7);
    ASSERT_LT(k, 7u);
    ++counts[k];
  }
  for (int c : counts) EXPECT_GT(c, 800);
}

TEST(GaussMarkov, StationaryStddevAndCorrelationTime) {
  Rng rng(5);
  GaussMarkov bias(0.5, 10.0);
  // Sampled every 1 s for a long time: variance sigma^2, lag-1 correlation exp(-1/10) = 0.905.
  double s2 = 0, lag = 0, prev = bias.at(0.0, rng);
  const int n = 100000;
  for (int i = 1; i <= n; ++i) {
    const double x = bias.at(static_cast<double>(i), rng);
    s2 += x * x;
    lag += x * prev;
    prev = x;
  }
  EXPECT_NEAR(std::sqrt(s2 / n), 0.5, 0.03);
  EXPECT_NEAR(lag / s2, std::exp(-0.1), 0.02);
}

TEST(GaussMarkov, NonPositiveTauIsAConstantBias) {
  Rng rng(9);
  GaussMarkov bias(1.0, 0.0);
  const double b0 = bias.at(0.0, rng);
  EXPECT_NE(b0, 0.0);
  EXPECT_EQ(bias.at(100.0, rng), b0);
}

}  // namespace
}  // namespace auvkit::sim
