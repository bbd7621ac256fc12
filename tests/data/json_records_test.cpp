#include "covernet/data/nuscenes/json_records.hpp"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::data::nuscenes {
namespace {

std::vector<std::string> tokens_of(std::string_view json) {
  std::vector<std::string> out;
  parse_json_records(json, "t.json", "thing", [&](const FlatRecord& r) { out.push_back(r.text("token")); });
  return out;
}

std::string error_of(std::string_view json,
                     const std::function<void(const FlatRecord&)>& f = [](const FlatRecord&) {}) {
  try {
    parse_json_records(json, "dir/t.json", "thing", f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(JsonRecords, ReadsFlatRecordsAndSkipsNestedValues) {
  std::vector<double> xs;
  std::vector<std::string> names;
  parse_json_records(
      R"([{"token": "a", "xyz": [1, 2.5, -3e2], "n": 7, "tags": ["p", "q"], "deep": {"k": [1, {"z": 2}]}},
          {"deep": [[1]], "token": "b", "xyz": [0, 0, 1], "n": -1, "tags": []}])",
      "t.json", "thing", [&](const FlatRecord& r) {
        const auto v = r.numbers("xyz", 3);
        xs.insert(xs.end(), v.begin(), v.end());
        for (const auto& s : r.strings("tags")) names.push_back(s);
        // An object is "other"; an array holding arrays is an array of "other" elements.
        if (r.index() == 0) {
          EXPECT_EQ(r.find("deep")->kind, FieldValue::Kind::kOther);
        } else {
          EXPECT_EQ(r.find("deep")->kind, FieldValue::Kind::kArray);
          EXPECT_TRUE(r.find("deep")->array_other);
        }
        EXPECT_EQ(r.integer("n"), r.index() == 0 ? 7 : -1);
      });
  EXPECT_EQ(xs, (std::vector<double>{1, 2.5, -300, 0, 0, 1}));
  EXPECT_EQ(names, (std::vector<std::string>{"p", "q"}));
  EXPECT_EQ(tokens_of("[]"), std::vector<std::string>{});
}

TEST(JsonRecords, TruncatedOrMalformedJsonNamesTheFileAndRecord) {
  EXPECT_NE(error_of(R"([{"token": "a"}, {"token": "b", "x": [1, 2)").find("dir/t.json: malformed JSON near byte"),
            std::string::npos);
  EXPECT_NE(error_of(R"([{"token": "a"}, {"token": "b", "x": [1, 2)").find("thing record 1"), std::string::npos);
  EXPECT_NE(error_of("").find("dir/t.json: malformed JSON"), std::string::npos);
  EXPECT_NE(error_of(R"({"token": "a"})").find("dir/t.json: expected a JSON array of thing records"),
            std::string::npos);
  EXPECT_NE(error_of(R"([{"token": "a"}, 3])").find("dir/t.json: thing record 1 is a scalar"), std::string::npos);
}

TEST(JsonRecords, FieldErrorsNameRecordTokenAndField) {
  const auto numbers3 = [](const FlatRecord& r) { r.numbers("translation", 3); };
  EXPECT_EQ(error_of(R"([{"token": "a", "translation": [1, 2, 3]}, {"token": "b", "translation": [1, 2]}])", numbers3),
            "dir/t.json: thing record 1 (token b): field 'translation' has 2 numbers, expected 3");
  EXPECT_EQ(error_of(R"([{"token": "a", "translation": [1, "x", 3]}])", numbers3),
            "dir/t.json: thing record 0 (token a): field 'translation' is not an array of numbers");
  EXPECT_EQ(error_of(R"([{"token": "a"}])", numbers3),
            "dir/t.json: thing record 0 (token a): field 'translation' is missing");
  EXPECT_EQ(error_of(R"([{"token": "zz"}])", [](const FlatRecord& r) { r.token("token"); }),
            "dir/t.json: thing record 0 (token zz): field 'token' 'zz' is not a token of 32 hex digits");
  EXPECT_EQ(error_of(R"([{"token": "a", "timestamp": 1.5}])", [](const FlatRecord& r) { r.integer("timestamp"); }),
            "dir/t.json: thing record 0 (token a): field 'timestamp' is not an integer");
}

TEST(JsonRecords, DecodesEscapesAndRejectsBadStrings) {
  std::string text;
  parse_json_records(R"([{"token": "a\"b\\c\/\n\u00e9\ud83d\ude00"}])", "t.json", "thing",
                     [&](const FlatRecord& r) { text = r.text("token"); });
  EXPECT_EQ(text, "a\"b\\c/\n\xc3\xa9\xf0\x9f\x98\x80");
  EXPECT_NE(error_of(R"([{"token": "a\x"}])").find("invalid escape"), std::string::npos);
  EXPECT_NE(error_of(R"([{"token": "\ud83d"}])").find("unpaired surrogate"), std::string::npos);
  EXPECT_NE(error_of("[{\"token\": \"a\tb\"}]").find("control character"), std::string::npos);
  EXPECT_NE(error_of(R"([{"n": 01}])").find("expected ',' or '}'"), std::string::npos);
  EXPECT_NE(error_of(R"([{"n": 1.}])").find("a digit must follow '.'"), std::string::npos);
  EXPECT_NE(error_of(R"([{"n": tru}])").find("invalid literal"), std::string::npos);
  EXPECT_NE(error_of(R"([{"n": 1}] x)").find("unexpected characters after the top-level array"), std::string::npos);
}

// The scanner reads every number of real mini's sample_annotation.json exactly as
// nlohmann's parser (and hence the devkit's json.load) does.
TEST(JsonRecords, NumbersEqualNlohmannOnRealMini) {
  COVERNET_REQUIRE_SHARED("nuscenes-mini-real/v1.0-mini/sample_annotation.json");
  const auto path = covernet::testing::shared_data() / "nuscenes-mini-real/v1.0-mini/sample_annotation.json";
  const nlohmann::json dom = nlohmann::json::parse(io::read_file(path));
  std::size_t n = 0;
  read_json_records(path, "sample_annotation", [&](const FlatRecord& r) {
    const nlohmann::json& d = dom[r.index()];
    ASSERT_EQ(r.text("token"), d["token"].get<std::string>());
    for (const char* key : {"translation", "size", "rotation"}) {
      const auto ours = r.numbers(key, d[key].size());
      for (std::size_t i = 0; i < ours.size(); ++i) ASSERT_EQ(ours[i], d[key][i].get<double>()) << key;
    }
    ASSERT_EQ(r.integer("num_lidar_pts"), d["num_lidar_pts"].get<std::int64_t>());
    ++n;
  });
  EXPECT_EQ(n, dom.size());
}

TEST(JsonRecords, LinksTreatEmptyAndNullAsNone) {
  parse_json_records(R"([{"prev": "", "next": null, "up": "0123456789abcdef0123456789abcdef"}])", "t.json",
                     "thing", [](const FlatRecord& r) {
                       EXPECT_FALSE(r.link("prev"));
                       EXPECT_FALSE(r.link("next"));
                       EXPECT_EQ(r.link("up")->str(), "0123456789abcdef0123456789abcdef");
                     });
}

}  // namespace
}  // namespace covernet::data::nuscenes
