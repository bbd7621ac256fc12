#include "covernet/synth/detail/token.hpp"

#include <gtest/gtest.h>

#include <set>

#include "covernet/core/random.hpp"

namespace covernet::synth {
namespace {

TEST(Token, Is32LowercaseHexAndDeterministic) {
  const std::string t = make_token(3, "sample", 17);
  EXPECT_EQ(t.size(), 32u);
  EXPECT_EQ(t.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_EQ(t, make_token(3, "sample", 17));
  EXPECT_NE(t, make_token(4, "sample", 17));
  EXPECT_NE(t, make_token(3, "scene", 17));
  EXPECT_NE(t, make_token(3, "sample", 18));
}

TEST(Token, UniqueOverManyIndices) {
  std::set<std::string> seen;
  for (std::uint64_t i = 0; i < 200000; ++i) ASSERT_TRUE(seen.insert(make_token(1, "sample_annotation", i)).second);
}

TEST(Random, ReproducibleAndInRange) {
  Random a(5), b(5);
  for (int i = 0; i < 1000; ++i) {
    const double u = a.uniform();
    EXPECT_EQ(u, b.uniform());
    EXPECT_GE(u, 0.0);
    EXPECT_LT(u, 1.0);
    const int k = a.integer(-2, 3);
    EXPECT_EQ(k, b.integer(-2, 3));
    EXPECT_GE(k, -2);
    EXPECT_LE(k, 3);
  }
  // The first draw of mt19937_64 seeded 5 is fixed by the standard: pins the stream.
  EXPECT_EQ(Random(5).uniform(), static_cast<double>(std::mt19937_64(5)() >> 11) * 0x1.0p-53);
  EXPECT_NE(derive_seed(1, 2, 3), derive_seed(1, 2, 4));
}

}  // namespace
}  // namespace covernet::synth
