#include "covernet/data/nuscenes/token.hpp"

#include <gtest/gtest.h>

#include <string>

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

// Every byte value at the first and last digit: the 22 hex digits parse, the other 234
// bytes (NUL and those >= 0x80 included) refuse the token.
TEST(Token, ParsesEachHexDigitAndRefusesEveryOtherByte) {
  for (const std::size_t at : {std::size_t{0}, std::size_t{31}}) {
    for (int c = 0; c < 256; ++c) {
      std::string text(32, '0');
      text[at] = static_cast<char>(c);
      const bool hex = (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f') || (c >= 'A' && c <= 'F');
      const auto t = Token::parse(text);
      ASSERT_EQ(t.has_value(), hex) << "byte " << c << " at " << at;
      if (!hex) continue;
      const int value = c <= '9' ? c - '0' : (c | 0x20) - 'a' + 10;
      EXPECT_EQ(at == 0 ? t->bytes[0] >> 4 : t->bytes[15] & 15, value) << "byte " << c;
    }
  }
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
