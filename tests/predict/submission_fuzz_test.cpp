// Seeded mutation test of the submission reader (run in the normal suite and under
// ASan/UBSan by `scripts/test --sanitize-parsers`): every mutation of a valid
// submission either parses into predictions that are finite, of the right shape and
// with usable probabilities, or fails with an InputError naming the file and the record
// or byte — never a crash, another exception type or a hang. Regressions follow.

#include <gtest/gtest.h>

#include <cmath>

#include "../support/input_error.hpp"
#include "../io/mutation_fuzz.hpp"
#include "covernet/core/error.hpp"
#include "covernet/predict/submission.hpp"

namespace covernet::predict {
namespace {

namespace fuzz = covernet::testing::fuzz;

Prediction prediction(const std::string& instance, int modes, double x0) {
  Prediction p;
  p.instance_token = instance;
  p.sample_token = std::string(32, '7');
  for (int m = 0; m < modes; ++m) {
    Trajectory t;
    for (int i = 0; i < 12; ++i) t.push_back({x0 + m + 0.5 * i, -1.25 * i});
    p.modes.push_back(t);
    p.probabilities.push_back(1.0 / (m + 1));
  }
  return p;
}

std::string error_of(const std::string& text) {
  return testing::input_error_of([&] { parse_submission(text, "sub.json"); }, "(no error)");
}

TEST(SubmissionFuzz, MutationsParseOrFailCleanly) {
  const std::vector<std::string> seeds = {
      submission_text({prediction(std::string(32, 'a'), 3, 100.0), prediction(std::string(32, 'b'), 1, -7.5)}),
      submission_text({prediction(std::string(32, 'c'), 2, 1e3)})};
  const std::vector<std::string> locators = {"byte ", "record ", "the top level"};
  for (const PredictionChecks& checks : {PredictionChecks{}, PredictionChecks{0, 0}}) {
    fuzz::run(seeds, fuzz::scaled(6000), 41 + checks.timesteps, {"submission", "fuzz/sub.json", locators},
              [&](const std::string& in) {
                for (const Prediction& p : parse_submission(in, "fuzz/sub.json", checks)) {
                  // What parses is what the metrics may use: finite, one probability per
                  // mode, normalisable.
                  if (p.modes.empty() || p.modes.size() != p.probabilities.size()) throw std::logic_error("shape");
                  for (const auto& mode : p.modes) {
                    for (const auto& v : mode) {
                      if (!std::isfinite(v.x) || !std::isfinite(v.y)) throw std::logic_error("non-finite point");
                    }
                  }
                  for (double q : normalized_probabilities(p)) {
                    if (!(q >= 0.0 && q <= 1.0)) throw std::logic_error("probability outside [0, 1]");
                  }
                }
              });
  }
}

TEST(SubmissionFuzzRegression, NumbersBeyondADoubleAreAnInputError) {
  // nlohmann throws json::out_of_range (not parse_error) for 1e400: it escaped as
  // another exception type.
  std::string text = submission_text({prediction(std::string(32, 'a'), 1, 3.0)});
  text.replace(text.find("3.0"), 3, "1e400");
  const std::string e = error_of(text);
  EXPECT_NE(e.find("sub.json: number 1e400 near byte " + std::to_string(text.find("1e400")) +
                   " is beyond the range of a double (predictions must be finite)"),
            std::string::npos) << e;
}

TEST(SubmissionFuzzRegression, NonFiniteAndNegativeValuesAreLocated) {
  const std::string base = submission_text({prediction(std::string(32, 'a'), 2, 3.0)});
  // NaN / Infinity are not JSON: refused with the hint.
  std::string text = base;
  text.replace(text.find("3.0"), 3, "NaN");
  EXPECT_NE(error_of(text).find("(NaN is not allowed: predictions must be finite)"), std::string::npos) << error_of(text);
  // null in place of a coordinate (Python's json writes NaN so only when asked).
  text = base;
  text.replace(text.find("3.0"), 3, "null");
  EXPECT_NE(error_of(text).find("record 0 (" + std::string(32, 'a') + "_" + std::string(32, '7') +
                                "): prediction mode 0, point 0 x is null, expected a number (NaN is not allowed)"),
            std::string::npos) << error_of(text);
  // A negative probability.
  text = base;
  text.replace(text.rfind("0.5"), 3, "-0.5");
  EXPECT_NE(error_of(text).find("sub.json: record 0: prediction"), std::string::npos) << error_of(text);
  EXPECT_NE(error_of(text).find("probability 1 is negative"), std::string::npos) << error_of(text);
  // Huge but finite coordinates are accepted (documented in docs/robustness.md: the
  // metrics compute in double; the off-road test maps them to no pixel).
  text = base;
  text.replace(text.find("3.0"), 3, "1e308");
  EXPECT_EQ(error_of(text), "(no error)");
}

}  // namespace
}  // namespace covernet::predict
