// on_road_first: hand-made modes on a half-plane "map", each expected order and
// probability worked out from the header's rules.

#include "covernet/eval/on_road_first.hpp"

#include <gtest/gtest.h>

#include <limits>
#include <map>
#include <memory>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::eval {
namespace {

// Drivable: the half plane x <= 10 m.
class LeftOfTenMetres final : public DrivableArea {
 public:
  bool contains(double x_m, double /*y_m*/) const override { return x_m <= 10.0; }
};

// 12 points from (x0, 0) moving dx a step sideways and 1 m a step forward: on the road
// while x0 + 11 dx <= 10 (a straight line: the devkit's spline passes through it).
predict::Trajectory line(double x0, double dx) {
  predict::Trajectory t;
  for (int i = 0; i < 12; ++i) t.push_back({x0 + dx * i, 1.0 * i});
  return t;
}

// (Built whole: assigning the short tokens one by one trips GCC 12's false -Wrestrict.)
predict::Prediction prediction(std::vector<predict::Trajectory> modes, std::vector<double> probabilities) {
  return predict::Prediction{std::string("i"), std::string("s"), std::move(modes), std::move(probabilities)};
}

const predict::Trajectory kOff = line(0.0, 2.0);     // reaches x = 22
const predict::Trajectory kOnA = line(0.0, 0.5);     // x <= 5.5
const predict::Trajectory kOnB = line(-3.0, -0.5);   // x <= -3
const predict::Trajectory kOff2 = line(12.0, 0.0);   // x = 12 throughout
const predict::Trajectory kOnC = line(1.0, 0.0);

TEST(OnRoadFirst, OffRoadModesLoseTheirProbabilityAndRankLast) {
  const LeftOfTenMetres area;
  // The most probable mode leaves the road: the two on-road ones share its mass in
  // proportion, 0.3 / 0.5 and 0.2 / 0.5, and it follows them with probability 0.
  const OnRoadFirstResult r = on_road_first(prediction({kOff, kOnA, kOnB}, {0.5, 0.3, 0.2}), area);
  EXPECT_EQ(r.tested, 3u);
  EXPECT_EQ(r.off_road, 1u);
  ASSERT_EQ(r.prediction.num_modes(), 3u);
  EXPECT_EQ(r.prediction.modes[0], kOnA);
  EXPECT_EQ(r.prediction.modes[1], kOnB);
  EXPECT_EQ(r.prediction.modes[2], kOff);
  EXPECT_DOUBLE_EQ(r.prediction.probabilities[0], 0.6);
  EXPECT_DOUBLE_EQ(r.prediction.probabilities[1], 0.4);
  EXPECT_EQ(r.prediction.probabilities[2], 0.0);
  EXPECT_EQ(r.prediction.token(), "i_s");
}

TEST(OnRoadFirst, StopsTestingOnceKeepOnRoadModesAreFound) {
  const LeftOfTenMetres area;
  OnRoadFirstOptions o;
  o.keep = 1;
  // Ranked: kOff (0.5), kOnA (0.3): found one on-road mode after two tests; kOnB is never
  // tested, and no off-road mode is needed to fill up.
  const OnRoadFirstResult r = on_road_first(prediction({kOnB, kOff, kOnA}, {0.2, 0.5, 0.3}), area, o);
  EXPECT_EQ(r.tested, 2u);
  EXPECT_EQ(r.off_road, 1u);
  ASSERT_EQ(r.prediction.num_modes(), 1u);
  EXPECT_EQ(r.prediction.modes[0], kOnA);
  EXPECT_DOUBLE_EQ(r.prediction.probabilities[0], 1.0);
}

TEST(OnRoadFirst, OffRoadModesFillUpInTheirOwnOrderUnderTheDevkitsRanking) {
  const LeftOfTenMetres area;
  OnRoadFirstOptions o;
  o.keep = 3;
  // One on-road mode (0.1) among three: out come it, then the two off-road modes with
  // probability 0. The devkit ranks equal probabilities later-first, so they are listed
  // least probable first and rank kOff (0.5) before kOff2 (0.4).
  const OnRoadFirstResult r = on_road_first(prediction({kOff2, kOnC, kOff}, {0.4, 0.1, 0.5}), area, o);
  ASSERT_EQ(r.prediction.num_modes(), 3u);
  EXPECT_EQ(r.prediction.modes[0], kOnC);
  EXPECT_DOUBLE_EQ(r.prediction.probabilities[0], 1.0);
  const std::vector<std::size_t> ranked = predict::modes_by_probability(r.prediction.probabilities);
  ASSERT_EQ(ranked.size(), 3u);
  EXPECT_EQ(r.prediction.modes[ranked[0]], kOnC);
  EXPECT_EQ(r.prediction.modes[ranked[1]], kOff);
  EXPECT_EQ(r.prediction.modes[ranked[2]], kOff2);
  // A submission of the top 2 keeps the on-road mode and the more probable off-road one.
  const predict::Prediction top2 = predict::keep_most_probable(r.prediction, 2);
  ASSERT_EQ(top2.num_modes(), 2u);
  EXPECT_EQ(top2.modes[0], kOnC);
  EXPECT_EQ(top2.modes[1], kOff);
}

TEST(OnRoadFirst, NothingToPreferLeavesThePredictionAsItWas) {
  const LeftOfTenMetres area;
  const predict::Prediction all_off = prediction({kOff, kOff2}, {0.7, 0.3});
  const OnRoadFirstResult r = on_road_first(all_off, area);
  EXPECT_EQ(r.tested, 2u);
  EXPECT_EQ(r.off_road, 2u);
  EXPECT_EQ(r.prediction.modes, all_off.modes);
  EXPECT_EQ(r.prediction.probabilities, all_off.probabilities);
  OnRoadFirstOptions every;
  every.keep = 0;
  const predict::Prediction all_on = prediction({kOnB, kOnA}, {0.25, 0.5});  // not normalised, not ranked
  const OnRoadFirstResult same = on_road_first(all_on, area, every);
  EXPECT_EQ(same.prediction.modes, all_on.modes);
  EXPECT_EQ(same.prediction.probabilities, all_on.probabilities);
}

TEST(OnRoadFirst, RefusesAnInvalidPrediction) {
  const LeftOfTenMetres area;
  EXPECT_THROW(on_road_first(prediction({kOnA, kOnB}, {1.0}), area), InputError);
  EXPECT_THROW(on_road_first(prediction({kOnA}, {-1.0}), area), InputError);
}

// A predictor that always says the same thing, for the wrapper.
class FixedPredictor final : public predict::Predictor {
 public:
  explicit FixedPredictor(predict::Prediction p) : p_(std::move(p)) {}
  std::string name() const override { return "fixed"; }
  predict::Prediction predict(const data::AgentSample& s) const override {
    predict::Prediction p = p_;
    p.instance_token = s.instance_token;
    p.sample_token = s.sample_token;
    return p;
  }

 private:
  predict::Prediction p_;
};

TEST(OnRoadFirstPredictor, ConditionsEachPredictionOnItsSamplesMap) {
  const LeftOfTenMetres area;
  std::map<std::string, int> asked;
  const DrivableAreaLookup lookup = [&](const std::string& map) -> const DrivableArea* {
    ++asked[map];
    return map == "singapore-onenorth" ? &area : nullptr;
  };
  const auto predictor = make_on_road_first_predictor(
      std::make_unique<FixedPredictor>(prediction({kOff, kOnA}, {0.9, 0.1})), lookup);
  EXPECT_EQ(predictor->name(), "fixed");
  data::AgentSample on_map, elsewhere;
  on_map.instance_token = std::string("a"), on_map.sample_token = std::string("b");
  on_map.map_name = std::string("singapore-onenorth");
  elsewhere.instance_token = std::string("c"), elsewhere.sample_token = std::string("d");
  elsewhere.map_name = std::string("boston-seaport");
  const predict::Prediction p = predictor->predict(on_map);
  ASSERT_EQ(p.num_modes(), 2u);
  EXPECT_EQ(p.modes[0], kOnA);
  EXPECT_EQ(p.probabilities, (std::vector<double>{1.0, 0.0}));
  EXPECT_EQ(p.token(), "a_b");
  // No area for the map: as the inner predictor said.
  EXPECT_EQ(predictor->predict(elsewhere).probabilities, (std::vector<double>{0.9, 0.1}));
  // A batch is conditioned sample by sample, in order.
  const std::vector<data::AgentSample> batch = {elsewhere, on_map};
  const std::vector<predict::Prediction> out = predictor->predict_batch(batch);
  ASSERT_EQ(out.size(), 2u);
  EXPECT_EQ(out[0].modes[0], kOff);
  EXPECT_EQ(out[1].modes[0], kOnA);
  EXPECT_EQ(asked["singapore-onenorth"], 2);
  EXPECT_EQ(asked["boston-seaport"], 2);
  EXPECT_THROW(make_on_road_first_predictor(nullptr, lookup), std::invalid_argument);
}

// The wiring `covernet predict` and the experiment share: every mode asked for when the
// ranking follows, and the `top` most probable on-road ones kept.
TEST(OnRoadFirstPredictor, TheWiringAsksForEveryModeAndKeepsTop) {
  EXPECT_EQ(modes_before_on_road_ranking(true, 5), std::numeric_limits<int>::max());
  EXPECT_EQ(modes_before_on_road_ranking(false, 5), 5);
  const LeftOfTenMetres area;
  int asked = 0;
  const DrivableAreaLookup lookup = [&](const std::string&) -> const DrivableArea* {
    ++asked;
    return &area;
  };
  auto inner = std::make_unique<FixedPredictor>(prediction({kOff, kOnA, kOff2, kOnB, kOnC}, {0.4, 0.25, 0.15, 0.12, 0.08}));
  const predict::Predictor* raw = inner.get();
  auto same = with_on_road_ranking(std::move(inner), /*on_road_first=*/false, 2, lookup);
  EXPECT_EQ(same.get(), raw) << "off: the predictor itself";
  data::AgentSample s;
  s.instance_token = std::string("a"), s.sample_token = std::string("b");
  s.map_name = std::string("m");
  EXPECT_EQ(same->predict(s).num_modes(), 5u);
  EXPECT_EQ(asked, 0);
  const auto ranked = with_on_road_ranking(std::move(same), /*on_road_first=*/true, 2, lookup);
  const predict::Prediction p = ranked->predict(s);
  // The two most probable on-road modes, renormalised: kOnA (0.25) and kOnB (0.12).
  ASSERT_EQ(p.num_modes(), 2u);
  EXPECT_EQ(p.modes[0], kOnA);
  EXPECT_EQ(p.modes[1], kOnB);
  EXPECT_NEAR(p.probabilities[0], 0.25 / 0.37, 1e-12);
  EXPECT_NEAR(p.probabilities[1], 0.12 / 0.37, 1e-12);
  EXPECT_EQ(asked, 1);
  EXPECT_THROW(with_on_road_ranking(std::make_unique<FixedPredictor>(prediction({kOnA}, {1.0})), true, 0, lookup),
               std::invalid_argument);
}

}  // namespace
}  // namespace covernet::eval
