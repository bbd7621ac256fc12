#include "covernet/io/json_file.hpp"

#include <gtest/gtest.h>

#include <fstream>

#include "../support/input_error.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"

namespace covernet::io {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string error_of(const std::string& text, const std::string& where = "cfg.json") {
  return testing::input_error_of([&] { parse_json_text(text, where); });
}

TEST(JsonFile, NestingIsCountedOutsideStringsOnly) {
  const std::string deepest = std::string(kMaxJsonDepth, '[') + std::string(kMaxJsonDepth, ']');
  EXPECT_EQ(json_too_deep_at(deepest), std::string::npos);
  // One level more: the opener of level 65 is byte 64.
  const std::string deeper = "[" + deepest + "]";
  EXPECT_EQ(json_too_deep_at(deeper), kMaxJsonDepth);
  // Brackets in strings, escaped quotes included, are text.
  const std::string in_string = "{\"a\": \"" + std::string(200, '[') + "\\\"" + std::string(200, '{') + "\"}";
  EXPECT_EQ(json_too_deep_at(in_string), std::string::npos);
  EXPECT_NO_THROW(parse_json_text(in_string, "x"));
  // Closers bring the depth down: 100 sibling arrays are 2 levels.
  std::string siblings = "[";
  for (int i = 0; i < 100; ++i) siblings += std::string(i ? "," : "") + "[1]";
  EXPECT_EQ(json_too_deep_at(siblings + "]"), std::string::npos);
}

TEST(JsonFile, RefusesRunawayNestingWithItsByteOffset) {
  // 100 000 levels: nlohmann parses them, but copying or dumping the value recursed once
  // per level and overflowed the stack.
  const std::string text = "{\"model\": " + std::string(100000, '[') + std::string(100000, ']') + "}";
  const std::string e = error_of(text);
  EXPECT_NE(e.find("cfg.json"), std::string::npos) << e;
  EXPECT_NE(e.find("nested deeper than 64 levels at byte " + std::to_string(10 + 63)), std::string::npos) << e;
}

TEST(JsonFile, LocatesSyntaxErrorsAndNumbersBeyondADouble) {
  EXPECT_NE(error_of("{\"a\": 1,}").find("cfg.json: not valid JSON"), std::string::npos);
  const std::string e = error_of("{\"lr\": 1e400}");
  EXPECT_NE(e.find("number 1e400 near byte 7 is beyond the range of a double"), std::string::npos) << e;
  EXPECT_EQ(parse_json_text("{\"a\": [1, 2]}", "x")["a"][1], 2);
}

TEST(JsonFile, ReadsAFileNamingItInErrors) {
  const fs::path dir = covernet::testing::temp_dir("json_file");
  std::ofstream(dir / "good.json") << "{\"epochs\": 3}";
  std::ofstream(dir / "bad.json") << "{\"epochs\": ";
  EXPECT_EQ(read_json_file(dir / "good.json")["epochs"], 3);
  try {
    read_json_file(dir / "bad.json");
    ADD_FAILURE() << "bad.json was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find((dir / "bad.json").string() + ": not valid JSON"), std::string::npos) << e.what();
  }
  EXPECT_THROW(read_json_file(dir / "missing.json"), InputError);
  fs::remove_all(dir);
}

TEST(JsonFile, ExcerptsAreShortAndCutMarked) {
  EXPECT_EQ(json_excerpt(json(1.5)), "1.5");
  EXPECT_EQ(json_excerpt(json::parse("[1,2]")), "[1,2]");
  EXPECT_EQ(json_excerpt(json::parse(R"({"a":[true,null]})")), R"({"a":[true,null]})");
  EXPECT_EQ(cut_for_message("short"), "short");
  EXPECT_EQ(cut_for_message(std::string(80, 'k')), std::string(80, 'k'));
  EXPECT_EQ(cut_for_message(std::string(81, 'k')), std::string(80, 'k') + "...");
  const std::string long_string = json_excerpt(json(std::string(10000, 'a')), 20);
  EXPECT_EQ(long_string, "\"" + std::string(19, 'a') + "...");
  json big = json::array();
  for (int i = 0; i < 10000; ++i) big.push_back(i);
  const std::string cut = json_excerpt(big, 20);
  EXPECT_EQ(cut.substr(0, 10), "[0,1,2,3,4");
  EXPECT_EQ(cut.size(), 23u);
  EXPECT_EQ(cut.substr(20), "...");
  // Invalid UTF-8 (possible in a json built in code, never in a parsed one) is replaced,
  // not thrown as type_error.316.
  EXPECT_NO_THROW(json_excerpt(json(std::string("\xc3\x28"))));
}

}  // namespace
}  // namespace covernet::io
