#include "covernet/core/error.hpp"

#include <gtest/gtest.h>

namespace covernet {
namespace {

TEST(InputError, ShowsControlBytesSoThatNoneCutsOrColoursTheMessage) {
  // A key "\u0000" from a config: before, what() ended at the NUL.
  const InputError nul(located("config.json", std::string("unknown field '\0'", 17)));
  EXPECT_STREQ(nul.what(), "config.json: unknown field '\\x00'");
  const InputError escape(std::string("name \x1b[31mred\x7f"));
  EXPECT_STREQ(escape.what(), "name \\x1b[31mred\\x7f");
  // Newlines, tabs and UTF-8 pass as they are.
  const InputError plain("two\nlines\tand \xc3\xa9");
  EXPECT_STREQ(plain.what(), "two\nlines\tand \xc3\xa9");
  EXPECT_EQ(located("", "what"), "what");
  EXPECT_EQ(located("f.json", "what"), "f.json: what");
}

}  // namespace
}  // namespace covernet
