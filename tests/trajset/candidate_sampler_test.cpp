#include "covernet/trajset/candidate_sampler.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "covernet/core/error.hpp"

namespace covernet::trajset {
namespace {

SampledCandidates sample(std::size_t n, std::uint64_t seed) {
  CandidateSamplerOptions options;
  options.count = n;
  options.seed = seed;
  return sample_candidates(options);
}

TEST(CandidateSampler, IsDeterministicForASeed) {
  EXPECT_EQ(sample(500, 9).futures.values(), sample(500, 9).futures.values());
  EXPECT_EQ(sample(500, 9).states, sample(500, 9).states);
  EXPECT_NE(sample(500, 9).futures.values(), sample(500, 10).futures.values());
}

TEST(CandidateSampler, FuturesArePhysicallyBounded) {
  const SampledCandidates s = sample(3000, 1);
  const TrajectorySet& f = s.futures;
  ASSERT_EQ(f.size(), 3000u);
  ASSERT_EQ(f.horizon(), 12u);
  ASSERT_EQ(s.states.size(), 3000u * 3);
  const double dt = 0.5;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const auto t = f.trajectory(i);
    // The first point lies ahead of the agent (+y), within what 0.5 s at <= 20 m/s allows.
    EXPECT_GE(t[1], -1e-3f) << i;
    EXPECT_LE(std::hypot(t[0], t[1]), 20.0 * dt + 1e-3) << i;
    EXPECT_GE(s.states[i * 3], 0.0f);
    double prev_x = 0, prev_y = 0, prev_vx = 0, prev_vy = 0;
    for (std::size_t k = 0; k < 12; ++k) {
      const double vx = (t[2 * k] - prev_x) / dt, vy = (t[2 * k + 1] - prev_y) / dt;
      EXPECT_LE(std::hypot(vx, vy), 20.0 + 1e-3) << i;
      if (k > 0) {
        // Sampled at 2 Hz, the second difference bounds the acceleration: longitudinal
        // <= 4 and lateral <= 4 m/s^2 give |a| <= 4 sqrt 2, plus discretisation slack.
        EXPECT_LE(std::hypot(vx - prev_vx, vy - prev_vy) / dt, 4.0 * std::sqrt(2.0) + 0.5) << i << " " << k;
      }
      prev_x = t[2 * k];
      prev_y = t[2 * k + 1];
      prev_vx = vx;
      prev_vy = vy;
    }
  }
}

TEST(CandidateSampler, IsMultimodal) {
  // Left turns, right turns and straight driving all occur: final headings spread.
  const TrajectorySet f = sample(2000, 2).futures;
  int left = 0, right = 0, straight = 0;
  for (std::size_t i = 0; i < f.size(); ++i) {
    const auto t = f.trajectory(i);
    const double heading = std::atan2(t[23] - t[21], t[22] - t[20]);  // agent frame: pi/2 ahead
    if (std::hypot(t[22] - t[20], t[23] - t[21]) < 0.5) continue;
    if (heading > M_PI / 2 + 0.6) ++left;
    else if (heading < M_PI / 2 - 0.6) ++right;
    else if (std::abs(heading - M_PI / 2) < 0.1) ++straight;
  }
  EXPECT_GT(left, 100);
  EXPECT_GT(right, 100);
  EXPECT_GT(straight, 600);
}

TEST(CandidateSampler, ValidatesOptions) {
  CandidateSamplerOptions options;
  options.horizon = 0;
  EXPECT_THROW(sample_candidates(options), InputError);
  options.horizon = 12;
  options.dt_s = 0.0;
  EXPECT_THROW(sample_candidates(options), InputError);
}

}  // namespace
}  // namespace covernet::trajset
