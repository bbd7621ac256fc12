#pragma once
// Deterministic random numbers (the synthetic world, the candidate sampler): mt19937_64 (specified bit for bit by the C++
// standard) with our own distributions, since the standard library's distributions are
// not specified and differ between implementations. Same seed -> same output everywhere.

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

namespace covernet {

class Random {
 public:
  explicit Random(std::uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1), 53 random bits.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  // Uniform integer in [lo, hi] (inclusive); the modulo bias is below 2^-40 for our ranges.
  int integer(int lo, int hi) {
    const std::uint64_t span = static_cast<std::uint64_t>(hi - lo) + 1;
    return lo + static_cast<int>(engine_() % span);
  }
  double normal(double mean, double sd) {
    const double u1 = 1.0 - uniform();  // (0, 1]: log is finite
    const double u2 = uniform();
    return mean + sd * std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
  }
  bool chance(double p) { return uniform() < p; }

 private:
  std::mt19937_64 engine_;
};

// SplitMix64's finaliser: a bijection on 64-bit words with good avalanche. Used to derive
// independent seeds (per map, per scene) and tokens from the user's seed.
constexpr std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// A seed for stream `stream` (e.g. "scene 17") derived from the user's seed.
constexpr std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t domain, std::uint64_t index) {
  return mix64(mix64(seed ^ mix64(domain)) + index);
}

}  // namespace covernet
