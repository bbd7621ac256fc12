#include "covernet/config/json_reader.hpp"

#include <gtest/gtest.h>

#include <limits>

#include "../support/input_error.hpp"

namespace covernet::config {
namespace {

using nlohmann::json;

template <typename F>
std::string error_of(F&& f) {
  return testing::input_error_of([&] { f(); }, "no error");
}

TEST(JoinPath, DotsFieldsAndAppendsIndices) {
  EXPECT_EQ(join_path("", "a"), "a");
  EXPECT_EQ(join_path("a", "b"), "a.b");
  EXPECT_EQ(join_path("models", "[2]"), "models[2]");
  EXPECT_EQ(join_path("models[2]", "training"), "models[2].training");
  EXPECT_EQ(join_path("a", ""), "a");
}

TEST(ObjectReader, ReadsPresentFieldsAndKeepsDefaults) {
  const json j = {{"n", 3}, {"x", 2.5}, {"s", "hi"}, {"b", true}, {"v", {1.0, 2.0}}, {"k", "adam"}};
  ObjectReader r(j, "f.json");
  int n = 0, absent = 7;
  double x = 0.0;
  std::string s;
  bool b = false;
  std::vector<double> v;
  Optimizer k = Optimizer::kSgd;
  r.integer("n", n);
  r.integer("missing", absent);
  r.number("x", x);
  r.string("s", s);
  r.boolean("b", b);
  r.numbers("v", v);
  r.enumeration("k", k);
  r.finish();
  EXPECT_EQ(n, 3);
  EXPECT_EQ(absent, 7);
  EXPECT_EQ(x, 2.5);
  EXPECT_EQ(s, "hi");
  EXPECT_TRUE(b);
  EXPECT_EQ(v, (std::vector<double>{1.0, 2.0}));
  EXPECT_EQ(k, Optimizer::kAdam);
}

TEST(ObjectReader, EveryMessageIsFileFieldPathWhat) {
  const json j = {{"a", {{"b", "x"}}}, {"typo", 1}};
  EXPECT_EQ(error_of([&] {
              ObjectReader r(j, "f.json");
              int b = 0;
              r.object("a")->integer("b", b);
            }),
            "f.json: a.b: expected an integer, got \"x\"");
  EXPECT_EQ(error_of([&] {
              ObjectReader r(j, "f.json");
              r.get("a");
              r.finish();
            }),
            "f.json: typo: unknown field");
  EXPECT_EQ(error_of([&] {
              ObjectReader r(j, "f.json");
              r.object("typo");
            }),
            "f.json: typo: expected a JSON object, got 1");
  EXPECT_EQ(error_of([&] {
              const json array = json::array();
              ObjectReader r(array, "f.json");
            }),
            "f.json: the top level must be a JSON object, got []");
  EXPECT_EQ(error_of([&] {
              ObjectReader r(j, "f.json", "models[1]");
              r.require("name", "a string");
            }),
            "f.json: models[1].name: is required (a string)");
  EXPECT_EQ(error_of([&] {
              ObjectReader r(j, "f.json", "models[1]");
              r.fail("", "'x': bad");
            }),
            "f.json: models[1]: 'x': bad");
}

TEST(ObjectReader, NullIsRefusedEverywhereTheSameWay) {
  // One rule for every config: null is not "absent".
  const json j = {{"n", nullptr}};
  for (int kind = 0; kind < 4; ++kind) {
    const std::string e = error_of([&] {
      ObjectReader r(j, "f.json");
      int i = 0;
      double d = 0;
      std::string s;
      bool b = false;
      if (kind == 0) r.integer("n", i);
      if (kind == 1) r.number("n", d);
      if (kind == 2) r.string("n", s);
      if (kind == 3) r.boolean("n", b);
    });
    EXPECT_EQ(e, "f.json: n: is null: leave the field out for its default") << kind;
  }
}

TEST(ObjectReader, IntegersAreNeverWrapped) {
  auto read_int = [](const json& v) {
    return error_of([&] {
      const json doc = json{{"n", v}};
    ObjectReader r(doc, "f.json");
      int n = 0;
      r.integer("n", n);
    });
  };
  EXPECT_EQ(read_int(4294967297ull), "f.json: n: 4294967297 is out of range (at most 2147483647)");
  EXPECT_EQ(read_int(-4294967297ll), "f.json: n: -4294967297 is out of range (at most 2147483647)");
  EXPECT_EQ(read_int(2.5), "f.json: n: expected an integer, got 2.5");
  EXPECT_EQ(read_int(2147483647), "no error");
  const std::string unsigned_negative = error_of([&] {
    const json doc = json{{"n", -1}};
    ObjectReader r(doc, "f.json");
    std::size_t n = 0;
    r.integer("n", n);
  });
  EXPECT_EQ(unsigned_negative, "f.json: n: -1 must be >= 0");
  const std::string below_min = error_of([&] {
    const json doc = json{{"n", 0}};
    ObjectReader r(doc, "f.json");
    int n = 5;
    r.integer("n", n, 1);
  });
  EXPECT_EQ(below_min, "f.json: n: 0 must be >= 1");  // 0 is an unsigned JSON integer
  const std::string list_below_min = error_of([&] {
    const json doc = {{"k", {0}}};
    ObjectReader r(doc, "f.json");
    std::vector<int> v;
    r.integers("k", v, 1, 10);
  });
  EXPECT_EQ(list_below_min, "f.json: k[0]: 0 is not an integer in [1, 10]");
}

TEST(ObjectReader, ListsAndKindsNameTheElement) {
  EXPECT_EQ(error_of([] {
              const json doc = json{{"e", {2, -1}}};
    ObjectReader r(doc, "f.json", "sets");
              std::vector<double> v;
              r.numbers("e", v);
            }),
            "f.json: sets.e[1]: -1 must be > 0");
  EXPECT_EQ(error_of([] {
              const json doc = json{{"k", {3, 3}}};
    ObjectReader r(doc, "f.json");
              std::vector<int> v;
              r.integers("k", v, 1, 10);
            }),
            "f.json: k[1]: 3 is listed twice");
  EXPECT_EQ(error_of([] {
              const json doc = json{{"k", {11}}};
    ObjectReader r(doc, "f.json");
              std::vector<int> v;
              r.integers("k", v, 1, 10);
            }),
            "f.json: k[0]: 11 is not an integer in [1, 10]");
  EXPECT_EQ(error_of([] {
              const json doc = json{{"kind", "lstm"}};
    ObjectReader r(doc, "f.json", "model");
              ModelKind k = ModelKind::kCoverNet;
              r.enumeration("kind", k);
            }),
            "f.json: model.kind: 'lstm' is not one of covernet, mtp, multipath");
  const std::string infinite = error_of([] {
    const json doc = json{{"x", std::numeric_limits<double>::infinity()}};
    ObjectReader r(doc, "f.json");
    double x = 0;
    r.number("x", x);
  });
  EXPECT_NE(infinite.find("f.json: x: "), std::string::npos) << infinite;
  EXPECT_NE(infinite.find("is not finite"), std::string::npos) << infinite;
}

}  // namespace
}  // namespace covernet::config
