#include "covernet/predict/prediction.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"

namespace covernet::predict {
namespace {

Prediction make(std::size_t modes, std::size_t t = 12) {
  Prediction p;
  p.instance_token = "inst";
  p.sample_token = "samp";
  for (std::size_t m = 0; m < modes; ++m) {
    Trajectory traj;
    for (std::size_t i = 0; i < t; ++i) traj.push_back({double(m), double(i)});
    p.modes.push_back(traj);
    p.probabilities.push_back(1.0 / double(modes));
  }
  return p;
}

// The message of the InputError that `f` throws ("" when it throws none).
template <class F>
std::string error_of(F f) {
  return testing::input_error_of([&] { f(); });
}

TEST(Prediction, TokenJoinsInstanceAndSample) { EXPECT_EQ(make(1).token(), "inst_samp"); }

TEST(Validate, AcceptsAWellFormedPrediction) {
  EXPECT_NO_THROW(validate(make(1)));
  EXPECT_NO_THROW(validate(make(25)));
}

TEST(Validate, RejectsMoreThan25ModesUnlessAllowed) {
  const auto msg = error_of([] { validate(make(26), {}, "sub.json"); });
  EXPECT_NE(msg.find("sub.json"), std::string::npos) << msg;
  EXPECT_NE(msg.find("inst_samp"), std::string::npos) << msg;
  EXPECT_NE(msg.find("26 modes"), std::string::npos) << msg;
  EXPECT_NO_THROW(validate(make(26), {.max_modes = 0}));
}

TEST(Validate, RejectsWrongShapes) {
  EXPECT_NE(error_of([] { validate(make(0)); }).find("no modes"), std::string::npos);
  EXPECT_NE(error_of([] { validate(make(1, 11)); }).find("11 points, expected 12"), std::string::npos);
  EXPECT_NO_THROW(validate(make(1, 11), {.timesteps = 0}));
  auto ragged = make(2);
  ragged.modes[1].pop_back();
  EXPECT_NE(error_of([&] { validate(ragged); }).find("mode 1 has 11 points"), std::string::npos);
  auto counts = make(2);
  counts.probabilities.pop_back();
  EXPECT_NE(error_of([&] { validate(counts); }).find("1 probabilities for 2 modes"), std::string::npos);
}

TEST(Validate, RejectsNonFiniteAndBadProbabilities) {
  auto nan = make(2);
  nan.modes[1][3].y = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(error_of([&] { validate(nan); }).find("mode 1, point 3 is not finite"), std::string::npos);
  auto neg = make(2);
  neg.probabilities = {1.2, -0.2};
  EXPECT_NE(error_of([&] { validate(neg); }).find("probability 1 is negative"), std::string::npos);
  auto zero = make(2);
  zero.probabilities = {0.0, 0.0};
  EXPECT_NE(error_of([&] { validate(zero); }).find("cannot be normalised"), std::string::npos);
  auto inf = make(1);
  inf.probabilities = {std::numeric_limits<double>::infinity()};
  EXPECT_NE(error_of([&] { validate(inf); }).find("not finite"), std::string::npos);
  auto unnormalised = make(2);
  unnormalised.probabilities = {3.0, 1.0};  // sums to 1 once normalised: accepted
  EXPECT_NO_THROW(validate(unnormalised));
  EXPECT_EQ(normalized_probabilities(unnormalised), (std::vector<double>{0.75, 0.25}));
}

TEST(ModesByProbability, MostProbableFirstTiesToTheLaterMode) {
  // numpy: np.flip(np.argsort([0.2, 0.5, 0.3])) = [1, 2, 0];
  //        np.flip(np.argsort([0.4, 0.4, 0.2])) = [1, 0, 2].
  EXPECT_EQ(modes_by_probability({0.2, 0.5, 0.3}), (std::vector<std::size_t>{1, 2, 0}));
  EXPECT_EQ(modes_by_probability({0.4, 0.4, 0.2}), (std::vector<std::size_t>{1, 0, 2}));
  EXPECT_EQ(modes_by_probability({0.25, 0.25, 0.25, 0.25}), (std::vector<std::size_t>{3, 2, 1, 0}));
}

TEST(KeepMostProbable, KeepsTopKInOriginalOrderRenormalised) {
  auto p = make(4);
  p.probabilities = {0.1, 0.4, 0.2, 0.3};
  const auto top = keep_most_probable(p, 2);
  ASSERT_EQ(top.num_modes(), 2u);
  EXPECT_EQ(top.modes[0][0].x, 1.0);  // mode 1 (0.4) then mode 3 (0.3), original order
  EXPECT_EQ(top.modes[1][0].x, 3.0);
  EXPECT_DOUBLE_EQ(top.probabilities[0], 0.4 / 0.7);
  EXPECT_DOUBLE_EQ(top.probabilities[1], 0.3 / 0.7);
  EXPECT_EQ(keep_most_probable(p, 10).num_modes(), 4u);
  // Ties rank as before: of three equal modes the two later ones are kept.
  auto tie = make(3);
  const auto kept = keep_most_probable(tie, 2);
  EXPECT_EQ(kept.modes[0][0].x, 1.0);
  EXPECT_EQ(kept.modes[1][0].x, 2.0);
  EXPECT_EQ(modes_by_probability(kept.probabilities), (std::vector<std::size_t>{1, 0}));
}

}  // namespace
}  // namespace covernet::predict
