#include "covernet/predict/submission.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "../support/input_error.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::predict {
namespace {

Prediction two_modes() {
  Prediction p;
  p.instance_token = "abc";
  p.sample_token = "def";
  for (int m = 0; m < 2; ++m) {
    Trajectory t;
    for (int i = 0; i < 12; ++i) t.push_back({100.125 + m + 0.1 * i, -3.0 / 7.0 * i});
    p.modes.push_back(t);
  }
  p.probabilities = {0.7, 0.3};
  return p;
}

// One record's JSON with `prediction` and `probabilities` as given (text).
std::string record(const std::string& prediction, const std::string& probabilities,
                   const std::string& instance = "abc", const std::string& sample = "def") {
  return R"({"instance": ")" + instance + R"(", "sample": ")" + sample + R"(", "prediction": )" + prediction +
         R"(, "probabilities": )" + probabilities + "}";
}

std::string points(int t, const std::string& point = "[1.5, 2.5]") {
  std::string s = "[";
  for (int i = 0; i < t; ++i) s += (i ? ", " : "") + point;
  return s + "]";
}

std::string modes(int m, const std::string& mode = points(12)) {
  std::string s = "[";
  for (int i = 0; i < m; ++i) s += (i ? ", " : "") + mode;
  return s + "]";
}

std::string error_of(const std::string& text) {
  return testing::input_error_of([&] { parse_submission(text, "sub.json"); });
}

TEST(Submission, RoundTripIsExact) {
  const auto dir = testing::temp_dir("submission_roundtrip");
  const auto path = dir / "predictions.json";
  write_submission(path, {two_modes()});
  const auto back = read_submission(path);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].token(), "abc_def");
  EXPECT_EQ(back[0].modes, two_modes().modes);  // bit for bit
  EXPECT_EQ(back[0].probabilities, two_modes().probabilities);
  // Keys in the devkit's order.
  const std::string text = io::read_file(path);
  EXPECT_LT(text.find("\"instance\""), text.find("\"sample\""));
  EXPECT_LT(text.find("\"sample\""), text.find("\"prediction\""));
  EXPECT_LT(text.find("\"prediction\""), text.find("\"probabilities\""));
  std::filesystem::remove_all(dir);
}

TEST(Submission, WriteRefusesAnInvalidPredictionAndLeavesNoFile) {
  const auto dir = testing::temp_dir("submission_refuse");
  auto bad = two_modes();
  bad.modes[1][4].x = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(write_submission(dir / "p.json", {bad}), InputError);
  EXPECT_FALSE(std::filesystem::exists(dir / "p.json"));
  EXPECT_THROW(write_submission(dir / "p.json", {two_modes(), two_modes()}), InputError);  // same token twice
  std::filesystem::remove_all(dir);
}

TEST(Submission, ReadsIntegersAndTheDevkitsShape) {
  const auto p = parse_submission("[" + record(modes(1, points(12, "[1, 2]")), "[1]") + "]", "x");
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].modes[0][11], (geometry::Vec2{1, 2}));
  EXPECT_EQ(p[0].probabilities, std::vector<double>{1.0});
  EXPECT_TRUE(parse_submission("[]", "x").empty());
}

TEST(Submission, BadSubmissionsGiveClearErrors) {
  struct Case {
    std::string text, expect;
  };
  const std::vector<Case> cases = {
      {"{", "sub.json: not valid JSON"},
      {"[" + record(modes(1, points(12, "[NaN, 1.0]")), "[1]") + "]", "NaN is not allowed"},
      {"[" + record(modes(1, points(12, "[null, 1.0]")), "[1]") + "]", "point 0 x is null"},
      {R"({"instance": "a"})", "top level is object, expected a list"},
      {"[" + record(modes(1, points(12, "[1.0, 2.0, 3.0]")), "[1]") + "]",
       "record 0 (abc_def): prediction mode 0, point 0 has 3 coordinates, expected 2"},
      {"[" + record(points(12), "[1]") + "]", "prediction mode 0, point 0 is number, expected a list"},
      {"[" + record(modes(1, points(11)), "[1]") + "]", "mode 0 has 11 points, expected 12"},
      {"[" + record(modes(26), points(26, "0.03")) + "]", "has 26 modes, more than the 25 allowed"},
      {"[" + record(modes(2), "[1]") + "]", "1 probabilities for 2 modes"},
      {"[" + record(modes(2), "[0.5, -0.5]") + "]", "probability 1 is negative"},
      {"[" + record(modes(1), "[0]") + "]", "cannot be normalised"},
      {"[" + record(modes(1), "[\"1\"]") + "]", "probability 0 is string, expected a number"},
      {R"([{"sample": "s", "prediction": [], "probabilities": []}])", "record 0: missing key \"instance\""},
      {R"([{"instance": 7, "sample": "s"}])", "\"instance\" is number, expected a string"},
      {"[" + record(modes(1), "[1]") + ", " + record(modes(1), "[1]") + "]",
       "record 1: token abc_def appears more than once"},
      {"[" + record("[]", "[]") + "]", "no modes"},
  };
  for (const auto& c : cases) {
    const std::string msg = error_of(c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << "input: " << c.text.substr(0, 120) << "\nmessage: " << msg;
    EXPECT_EQ(msg.rfind("sub.json", 0), 0u) << msg;  // every message names the file first
  }
}

TEST(Submission, ReadsTheDevkitReferenceFiles) {
  COVERNET_REQUIRE_SHARED("reference/predictions_physics_oracle_scene-0103.json");
  for (const char* model : {"constant_velocity_heading", "physics_oracle"}) {
    const auto p = read_submission(testing::shared_data() / "reference" /
                                   (std::string("predictions_") + model + "_scene-0103.json"));
    ASSERT_EQ(p.size(), 43u);
    EXPECT_EQ(p[0].token(), "200c440c0e9b4627ad4f3047227016a2_3950bd41f74548429c0f7700ff3d8269");
    for (const auto& q : p) {
      EXPECT_EQ(q.num_modes(), 1u);
      EXPECT_EQ(q.num_timesteps(), 12u);
    }
  }
  EXPECT_DOUBLE_EQ(read_submission(testing::shared_data() / "reference" /
                                   "predictions_constant_velocity_heading_scene-0103.json")[0]
                       .modes[0][0]
                       .x,
                   591.273455979651);
}

TEST(Submission, MissingFileIsNamed) {
  try {
    read_submission("/nonexistent/predictions.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/predictions.json"), std::string::npos);
  }
}

}  // namespace
}  // namespace covernet::predict
