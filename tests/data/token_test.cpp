#include "covernet/data/nuscenes/token.hpp"

#include <gtest/gtest.h>

namespace covernet::data::nuscenes {
namespace {

TEST(Token, RoundTripsHexInLowerCase) {
  const auto t = Token::parse("3950BD41f74548429c0f7700ff3d8269");
  ASSERT_TRUE(t);
  EXPECT_EQ(t->str(), "3950bd41f74548429c0f7700ff3d8269");
  EXPECT_EQ(t->bytes[0], 0x39);
  EXPECT_EQ(t->bytes[15], 0x69);
}

TEST(Token, RefusesWhatIsNotThirtyTwoHexDigits) {
  EXPECT_FALSE(Token::parse(""));
  EXPECT_FALSE(Token::parse("4"));
  EXPECT_FALSE(Token::parse("3950bd41f74548429c0f7700ff3d826"));    // 31
  EXPECT_FALSE(Token::parse("3950bd41f74548429c0f7700ff3d82690"));  // 33
  EXPECT_FALSE(Token::parse("01a3b994-8aa9-450d-865a-ceb0666c90f"));
  EXPECT_FALSE(Token::parse("g950bd41f74548429c0f7700ff3d8269"));
}

TEST(TokenIndex, FindsEveryTokenAndReportsDuplicates) {
  std::vector<Token> tokens;
  for (int i = 0; i < 100; ++i) {
    Token t;
    t.bytes[3] = static_cast<std::uint8_t>(97 * i % 256);
    t.bytes[0] = static_cast<std::uint8_t>(i);
    tokens.push_back(t);
  }
  TokenIndex index;
  EXPECT_FALSE(index.build(tokens));
  for (int i = 0; i < 100; ++i) EXPECT_EQ(index.find(tokens[i]), static_cast<RecordIndex>(i));
  Token absent;
  absent.bytes[0] = 200;
  EXPECT_FALSE(index.find(absent));
  tokens.push_back(tokens[42]);
  EXPECT_EQ(index.build(tokens), RecordIndex{100});
}

}  // namespace
}  // namespace covernet::data::nuscenes
