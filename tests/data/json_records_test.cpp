#include "covernet/data/nuscenes/detail/json_records.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <array>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>

#include "../support/input_error.hpp"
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
  return testing::input_error_of([&] { parse_json_records(json, "dir/t.json", "thing", f); }, "(no error)");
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

// The scanner's own decimal fast path (Clinger's) and its integer path against strtod /
// from_chars, bit for bit, over numbers of every length around the limits: 15-20
// digits, mantissas near 2^53, up to 25 fraction digits, signs, zeros and exponents.
TEST(JsonRecords, NumbersEqualStrtodBitForBit) {
  std::mt19937_64 rng(20);
  std::vector<std::string> texts = {"0",   "-0",  "0.0", "-0.0", "9007199254740992", "9007199254740993",
                                    "0.9007199254740993", "900719925474099.3", "-1.0000000000000002",
                                    "999999999999999999", "-999999999999999999", "9223372036854775807",
                                    "-9223372036854775808", "9223372036854775808", "12345678901234567890",
                                    "0.0000000000000000000001", "1.5e3", "2E-5", "7e+2", "-0.07697135254130444"};
  for (int n = 0; n < 20000; ++n) {
    std::string t = rng() % 4 == 0 ? "-" : "";
    const int int_digits = 1 + static_cast<int>(rng() % 20), frac_digits = static_cast<int>(rng() % 26);
    if (rng() % 3 == 0) {
      t += '0';  // a 0.xxx number
    } else {
      t += static_cast<char>('1' + rng() % 9);
      for (int d = 1; d < int_digits; ++d) t += static_cast<char>('0' + rng() % 10);
    }
    if (frac_digits > 0) {
      t += '.';
      for (int d = 0; d < frac_digits; ++d) t += static_cast<char>('0' + rng() % 10);
    }
    if (rng() % 8 == 0) {
      t += 'e';
      t += std::to_string(static_cast<int>(rng() % 40) - 20);
    }
    texts.push_back(t);
  }
  for (const std::string& t : texts) {
    parse_json_records("[{\"x\": " + t + ", \"v\": [" + t + "]}]", "t.json", "thing", [&](const FlatRecord& r) {
      const double want = std::strtod(t.c_str(), nullptr);
      const FieldValue& x = *r.find("x");
      // An integer's value is its int64's, so "-0" is +0.0 there, as nlohmann reads it.
      const bool integer_zero = want == 0 && t.find_first_of(".eE") == std::string::npos;
      if (!integer_zero) {
        ASSERT_EQ(std::memcmp(&x.number, &want, sizeof want), 0) << t << ": " << x.number << " vs " << want;
      }
      ASSERT_EQ(r.number_span("v", 1)[0], want) << t;
      std::int64_t i = 0;
      const bool is_int = t.find_first_of(".eE") == std::string::npos &&
                          std::from_chars(t.data(), t.data() + t.size(), i).ec == std::errc();
      ASSERT_EQ(x.is_integer, is_int) << t;
      if (is_int) {
        ASSERT_EQ(x.integer, i) << t;
      }
    });
  }
}

// Strings cross the scanner's eight-byte steps at every offset: a stop byte (quote,
// escape, control character) at each position is found, and bytes >= 0x80 are kept.
TEST(JsonRecords, StringsAreScannedExactlyAtEveryOffset) {
  for (std::size_t len = 0; len < 40; ++len) {
    for (std::size_t at = 0; at <= len; ++at) {
      // (Concatenated rather than insert()ed: GCC 12 warns falsely on insert.)
      const auto with = [&](const char* middle) { return std::string(at, 'x') + middle + std::string(len - at, 'x'); };
      const std::string plain = with("\xc3\xa9"), escaped = with("\\\"");
      std::string text;
      parse_json_records("[{\"s\": \"" + plain + "\", \"e\": \"" + escaped + "\"}]", "t.json", "thing",
                         [&](const FlatRecord& r) {
                           EXPECT_EQ(r.text("s"), plain);
                           text = r.text("e");
                         });
      EXPECT_EQ(text, with("\"")) << len << " " << at;
      EXPECT_NE(error_of("[{\"s\": \"" + with("\x01") + "\"}]").find("control character inside a string"), std::string::npos)
          << len << " " << at;
    }
  }
}

// A file larger than the step after which the scanned pages are handed back: every record
// is read, and an error after the hand-back still names the right record and byte.
TEST(JsonRecords, ReadsAMappedFileBeyondThePagesHandedBack) {
  const auto dir = std::filesystem::temp_directory_path() / ("covernet_json_records_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::string bytes = "[\n";
  const std::size_t n = 40000;  // ~12 MB, past the 4 MB step three times
  for (std::size_t i = 0; i < n; ++i) {
    char token[33];
    std::snprintf(token, sizeof token, "%032zx", i);
    bytes += std::string(i ? ",\n" : "") + "{\"token\": \"" + token + "\", \"pad\": \"" + std::string(250, 'p') +
             "\", \"i\": " + std::to_string(i) + "}";
  }
  std::size_t count = 0;
  io::write_file_atomic(dir / "ok.json", [&](std::ostream& o) { o << bytes << "\n]\n"; });
  read_json_records(dir / "ok.json", "thing", [&](const FlatRecord& r) {
    ASSERT_EQ(r.integer("i"), static_cast<std::int64_t>(r.index()));
    ++count;
  });
  EXPECT_EQ(count, n);
  io::write_file_atomic(dir / "bad.json", [&](std::ostream& o) { o << bytes << ",\n?"; });
  std::string error;
  try {
    read_json_records(dir / "bad.json", "thing", [](const FlatRecord&) {});
  } catch (const InputError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("thing record 40000 is a scalar, expected an object"), std::string::npos) << error;
  try {
    io::write_file_atomic(dir / "empty.json", [](std::ostream&) {});
    read_json_records(dir / "empty.json", "thing", [](const FlatRecord&) {});
    error = "(no error)";
  } catch (const InputError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("empty.json: malformed JSON near byte 0 (in thing record 0): the file is empty"),
            std::string::npos)
      << error;
  try {
    read_json_records(dir / "absent.json", "thing", [](const FlatRecord&) {});
    error = "(no error)";
  } catch (const InputError& e) {
    error = e.what();
  }
  EXPECT_NE(error.find("absent.json: no such file"), std::string::npos) << error;
  std::filesystem::remove_all(dir);
}

// Records as read_json_records_in_halves hands them over, joined: "<index in the file>
// <i>" per record, and how often it restarted.
struct HalvesRead {
  std::vector<std::string> records;
  std::array<std::size_t, 2> per_half{};
  int restarts = 0;
  std::string error;
};

HalvesRead read_in_halves(const std::filesystem::path& path,
                          const std::function<void(const FlatRecord&)>& check = [](const FlatRecord&) {}) {
  HalvesRead out;
  std::array<std::vector<std::int64_t>, 2> halves;
  try {
    read_json_records_in_halves(
        path, "thing", 1,
        [&](int half, const FlatRecord& r) {
          check(r);
          halves[static_cast<std::size_t>(half)].push_back(r.integer("i"));
        },
        [&] {
          for (auto& h : halves) h.clear();
          ++out.restarts;
        });
  } catch (const InputError& e) {
    out.error = e.what();
  }
  for (std::size_t h = 0; h < 2; ++h) {
    out.per_half[h] = halves[h].size();
    for (const std::int64_t i : halves[h]) out.records.push_back(std::to_string(i));
  }
  return out;
}

std::string sequential_error(const std::filesystem::path& path,
                             const std::function<void(const FlatRecord&)>& check = [](const FlatRecord&) {}) {
  try {
    read_json_records(path, "thing", check);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(no error)";
}

// Two threads give the records of one, in order; a split guessed inside a string (which
// holds "},{") is caught and the file read again on one thread.
TEST(JsonRecords, HalvesGiveTheRecordsOfTheSequentialRead) {
  const auto dir = covernet::testing::temp_dir("json_halves");
  std::string bytes = "[";
  std::vector<std::string> expected;
  for (int i = 0; i < 501; ++i) {
    bytes += std::string(i ? ",\n " : "") + "{\"i\": " + std::to_string(i) + ", \"s\": \"ab\"}";
    expected.push_back(std::to_string(i));
  }
  io::write_file_atomic(dir / "ok.json", [&](std::ostream& o) { o << bytes << "]"; });
  const HalvesRead ok = read_in_halves(dir / "ok.json");
  EXPECT_EQ(ok.error, "");
  EXPECT_EQ(ok.records, expected);
  EXPECT_EQ(ok.restarts, 0);
  EXPECT_GT(ok.per_half[1], 200u);  // it did split, near the middle

  // One record whose string spans the middle and looks like record boundaries.
  std::string trap = "[{\"i\": 0}, {\"i\": 1, \"s\": \"";
  for (int k = 0; k < 200; ++k) trap += "}, {\\\"i\\\": 7}, {";
  trap += "\"}, {\"i\": 2}]";
  io::write_file_atomic(dir / "trap.json", [&](std::ostream& o) { o << trap; });
  const HalvesRead trapped = read_in_halves(dir / "trap.json");
  EXPECT_EQ(trapped.error, "");
  EXPECT_EQ(trapped.records, (std::vector<std::string>{"0", "1", "2"}));
  EXPECT_EQ(trapped.restarts, 1);
}

// An error in either half, in the scan or from on_record, is the one-thread read's word
// for word (record numbers counted from the top of the file), and so is the first of two.
TEST(JsonRecords, HalvesReportTheSequentialReadsError) {
  const auto dir = covernet::testing::temp_dir("json_halves_errors");
  const auto write = [&](const std::string& name, int bad, const std::string& bad_record) {
    std::string bytes = "[";
    for (int i = 0; i < 400; ++i) {
      bytes += std::string(i ? ",\n" : "") + (i == bad ? bad_record : "{\"i\": " + std::to_string(i) + "}");
    }
    io::write_file_atomic(dir / name, [&](std::ostream& o) { o << bytes << "]"; });
    return dir / name;
  };
  const auto no_seven = [](const FlatRecord& r) {
    if (r.integer("i") % 100 == 77) r.fail("i", "ends in 77");
  };
  const auto integer = [](const FlatRecord& r) { r.integer("i"); };
  const std::vector<std::pair<std::filesystem::path, std::function<void(const FlatRecord&)>>> cases = {
      {write("syntax_late.json", 350, "{\"i\": 350,}"), integer},     // in the second half
      {write("syntax_early.json", 20, "{\"i\" 20}"), integer},        // in the first
      {write("field_late.json", 390, "{\"i\": \"x\"}"), integer},   // from on_record, second half
      {write("clean.json", -1, ""), no_seven}};                      // 77, 177, 277, 377: the first
  for (const auto& [path, check] : cases) {
    const std::string expected = sequential_error(path, check);
    ASSERT_NE(expected, "(no error)");
    const HalvesRead got = read_in_halves(path, check);
    EXPECT_EQ(got.error, expected) << path;
    EXPECT_EQ(got.restarts, 1) << path;
  }
  EXPECT_NE(sequential_error(dir / "syntax_late.json").find("(in thing record 350)"), std::string::npos);
  EXPECT_NE(sequential_error(dir / "clean.json", no_seven).find("thing record 77: field 'i' ends in 77"),
            std::string::npos);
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
