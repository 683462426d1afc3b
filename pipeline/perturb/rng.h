#pragma once
// The perturbations' random numbers: xoshiro256** seeded through splitmix64, with our own
// uniform, integer, weighted and normal transforms. <random> distributions are deliberately not
// used: their algorithms are implementation-defined, so the same seed would give different
// negatives with another standard library. Only IEEE-exact operations plus std::log and
// std::sqrt are involved, so the draws are identical on every machine with the same libm.
#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

namespace tbv {

class PerturbRng {
 public:
  explicit PerturbRng(std::uint64_t seed);

  /// The next raw 64-bit output.
  std::uint64_t next();
  /// Uniform in [0, 1) with 53 random bits.
  double uniform01();
  /// Uniform integer in [0, n); n must be > 0.
  std::size_t index(std::size_t n);
  /// Uniform integer in [lo, hi] (inclusive); lo <= hi.
  int uniform_int(int lo, int hi);
  /// An index drawn with probability proportional to weights[i] (all >= 0, sum > 0).
  std::size_t weighted_index(const std::vector<double>& weights);
  /// A normal draw (Marsaglia's polar method; the spare value is discarded so each draw
  /// consumes a well-defined amount of the stream).
  double normal(double mean, double sigma);

 private:
  std::array<std::uint64_t, 4> state_{};
};

/// The seed of one (log, frame, change type) under one perturb configuration:
/// hash_combine(stable_hash64(log_id), timestamp, class index, stable_hash64(config hash)).
std::uint64_t perturbation_seed(std::string_view log_id, std::int64_t timestamp_ns, int class_index,
                                std::string_view perturb_config_hash);

}  // namespace tbv
