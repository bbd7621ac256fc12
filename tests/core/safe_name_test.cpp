#include "covernet/core/safe_name.hpp"

#include <gtest/gtest.h>

#include "covernet/core/error.hpp"

namespace covernet {
namespace {

TEST(SafeFileStem, AcceptsTokensAndSceneNames) {
  EXPECT_EQ(safe_file_stem("bc38961ca0ac4b14ab90e547ba79fbb6_39586f9d59004284a7114a68825e8eec", "token"),
            "bc38961ca0ac4b14ab90e547ba79fbb6_39586f9d59004284a7114a68825e8eec");
  EXPECT_EQ(safe_file_stem("scene-0103", "scene name"), "scene-0103");
  EXPECT_EQ(safe_file_stem("boston-seaport", "map name"), "boston-seaport");
  EXPECT_EQ(safe_file_stem("a.b", "x"), "a.b");  // a dot inside is fine
}

TEST(SafeFileStem, RejectsEverythingThatCouldLeaveTheFolder) {
  for (std::string_view bad : {"", ".", "..", "../x", "a/b", "/etc/passwd", "a\\b", ".hidden", "-rf", "c:x"}) {
    EXPECT_FALSE(unsafe_file_stem_reason(bad).empty()) << "'" << bad << "'";
    EXPECT_THROW(safe_file_stem(bad, "token"), InputError) << "'" << bad << "'";
  }
  EXPECT_FALSE(unsafe_file_stem_reason(std::string(201, 'a')).empty());
  EXPECT_TRUE(unsafe_file_stem_reason(std::string(200, 'a')).empty());
  EXPECT_FALSE(unsafe_file_stem_reason(std::string("a\0b", 3)).empty());
  EXPECT_FALSE(unsafe_file_stem_reason("a\nb").empty());
  EXPECT_FALSE(unsafe_file_stem_reason("caf\xc3\xa9").empty());
}

TEST(SafeFileStem, MessageNamesWhereWhatAndWhy) {
  try {
    safe_file_stem("../../etc\n", "instance token", "split.json: record 3");
    FAIL() << "no throw";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_EQ(m, "split.json: record 3: instance token '../../etc\\x0a' cannot be a file name: it starts with '.'");
  }
}

}  // namespace
}  // namespace covernet
