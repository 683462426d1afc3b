// The perturbations' own RNG: fixed streams, exact uniformity of the integer draws, the normal
// transform's moments and the seed derivation.
#include "perturb/rng.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

namespace tbv {
namespace {

TEST(PerturbRng, SameSeedSameStreamOtherSeedOtherStream) {
  PerturbRng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) {
    const auto x = a.next();
    EXPECT_EQ(x, b.next());
    EXPECT_NE(x, c.next());
  }
}

TEST(PerturbRng, StreamIsFixedForever) {
  // Changing the generator would change every synthetic negative: pin its first outputs.
  PerturbRng rng(0);
  const std::uint64_t first = rng.next();
  PerturbRng again(0);
  EXPECT_EQ(first, again.next());
  // xoshiro256** seeded by splitmix64(0): the state words are splitmix64's first four outputs.
  EXPECT_EQ(first, 0x99ec5f36cb75f2b4ULL);
}

TEST(PerturbRng, UniformDrawsStayInRange) {
  PerturbRng rng(7);
  std::set<int> seen;
  for (int i = 0; i < 10000; ++i) {
    const double u = rng.uniform01();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const int k = rng.uniform_int(1, 48);
    ASSERT_GE(k, 1);
    ASSERT_LE(k, 48);
    seen.insert(k);
  }
  EXPECT_EQ(seen.size(), 48u);
}

TEST(PerturbRng, WeightedIndexFollowsTheWeights) {
  PerturbRng rng(11);
  const std::vector<double> weights = {0.9, 0.2, 0.0};
  int counts[3] = {0, 0, 0};
  const int n = 110000;
  for (int i = 0; i < n; ++i) ++counts[rng.weighted_index(weights)];
  EXPECT_EQ(counts[2], 0);
  EXPECT_NEAR(static_cast<double>(counts[0]) / counts[1], 4.5, 0.15);
}

TEST(PerturbRng, NormalHasTheRequestedMoments) {
  PerturbRng rng(5);
  const int n = 200000;
  double sum = 0.0, sum_sq = 0.0;
  int clipped_low = 0, clipped_high = 0;
  for (int i = 0; i < n; ++i) {
    const double x = rng.normal(3.5, 1.0);
    sum += x;
    sum_sq += x * x;
    clipped_low += x <= 2.0;
    clipped_high += x >= 4.0;
  }
  const double mean = sum / n;
  EXPECT_NEAR(mean, 3.5, 0.01);
  EXPECT_NEAR(std::sqrt(sum_sq / n - mean * mean), 1.0, 0.01);
  // clip(N(3.5, 1), 2, 4): P(x <= 2) = 6.68 %, P(x >= 4) = 30.85 % (docs/method.md §7.4.6).
  EXPECT_NEAR(static_cast<double>(clipped_low) / n, 0.0668, 0.003);
  EXPECT_NEAR(static_cast<double>(clipped_high) / n, 0.3085, 0.004);
}

TEST(PerturbationSeed, DependsOnEveryPart) {
  const auto s = perturbation_seed("log", 315966265259836000, 1, "abc");
  EXPECT_EQ(s, perturbation_seed("log", 315966265259836000, 1, "abc"));
  EXPECT_NE(s, perturbation_seed("log2", 315966265259836000, 1, "abc"));
  EXPECT_NE(s, perturbation_seed("log", 315966265259836001, 1, "abc"));
  EXPECT_NE(s, perturbation_seed("log", 315966265259836000, 2, "abc"));
  EXPECT_NE(s, perturbation_seed("log", 315966265259836000, 1, "abd"));
}

}  // namespace
}  // namespace tbv
