#include "covernet/eval/evaluate.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "../support/input_error.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/eval/polygon_drivable_area.hpp"
#include "covernet/predict/physics.hpp"
#include "devkit_fixtures.hpp"

namespace covernet::eval {
namespace {

using predict::Prediction;
using predict::Trajectory;

Prediction straight(const std::string& instance, double offset_y, std::size_t modes = 1) {
  Prediction p;
  p.instance_token = instance;
  p.sample_token = "s";
  for (std::size_t m = 0; m < modes; ++m) {
    Trajectory t;
    for (int i = 0; i < 12; ++i) t.push_back({double(i), offset_y + double(m)});
    p.modes.push_back(t);
    p.probabilities.push_back(1.0 / double(modes));
  }
  return p;
}

GroundTruthByToken truth_along_x(const std::vector<std::string>& instances) {
  GroundTruthByToken truth;
  for (const auto& i : instances) {
    Trajectory t;
    for (int k = 0; k < 12; ++k) t.push_back({double(k), 0.0});
    truth[i + "_s"] = {t, "boston-seaport"};
  }
  return truth;
}

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); });
}

TEST(Evaluate, HandComputedAggregation) {
  // a: 1 m off everywhere; b: exactly 2 m off (a devkit miss and a paper hit);
  // c: three modes 3, 4, 5 m off, equally likely (the later mode ranks first).
  const auto truth = truth_along_x({"a", "b", "c"});
  const std::vector<Prediction> preds = {straight("a", 1.0), straight("b", 2.0), straight("c", 3.0, 3)};
  const MetricsReport r = evaluate(preds, truth);
  EXPECT_EQ(r.n, 3u);
  // c ranks 5 m, 4 m, 3 m: top-1 5 m, top-5 and top-10 (all three) 3 m.
  EXPECT_DOUBLE_EQ(r.min_ade_k[0], (1.0 + 2.0 + 5.0) / 3);
  EXPECT_DOUBLE_EQ(r.min_ade_k[1], (1.0 + 2.0 + 3.0) / 3);
  EXPECT_DOUBLE_EQ(r.min_ade_k[2], (1.0 + 2.0 + 3.0) / 3);
  EXPECT_DOUBLE_EQ(r.min_fde_k[0], (1.0 + 2.0 + 5.0) / 3);
  EXPECT_DOUBLE_EQ(r.miss_rate_k[0], 2.0 / 3);  // b (>= 2 m) and c
  EXPECT_DOUBLE_EQ(r.miss_rate_k[2], 2.0 / 3);
  EXPECT_DOUBLE_EQ(r.paper_hit_rate, 2.0 / 3);  // a and b (<= 2 m)
  EXPECT_DOUBLE_EQ(r.paper_fde_1, (1.0 + 2.0 + 5.0) / 3);
  EXPECT_DOUBLE_EQ(r.paper_min_ade_k[3], 2.0);  // minADE_15
  EXPECT_FALSE(r.off_road_rate.has_value());

  const auto j = r.to_json();
  EXPECT_EQ(j.at("n"), 3);
  EXPECT_EQ(j.at("devkit").at("MinADEK").at("RowMean").size(), 3u);
  EXPECT_EQ(j.at("devkit").at("MinFDEK").at("RowMean").size(), 3u);
  EXPECT_EQ(j.at("devkit").at("MissRateTopK_2").at("RowMean").size(), 3u);
  EXPECT_FALSE(j.at("devkit").contains("OffRoadRate"));
  for (const char* key : {"minADE_1", "minADE_5", "minADE_10", "minADE_15", "FDE_1", "HitRate_5_2m"}) {
    EXPECT_TRUE(j.at("paper").contains(key)) << key;
  }
}

TEST(Evaluate, OffRoadRateWithAHandMadeArea) {
  // Drivable: y <= 2.5 m. a (y = 1) is on the road; c's modes at y = 3, 4, 5 are not.
  struct Below final : DrivableArea {
    bool contains(double, double y) const override { return y <= 2.5; }
  } below;
  const auto truth = truth_along_x({"a", "c"});
  const auto r = evaluate({straight("a", 1.0), straight("c", 2.0, 3)}, truth, {},
                          [&](const std::string& map) -> const DrivableArea* {
                            return map == "boston-seaport" ? &below : nullptr;
                          });
  ASSERT_TRUE(r.off_road_rate.has_value());
  EXPECT_DOUBLE_EQ(*r.off_road_rate, (0.0 + 2.0 / 3.0) / 2);  // c: 2 of 3 modes off
  EXPECT_EQ(r.to_json().at("devkit").at("OffRoadRate").at("RowMean").size(), 1u);
  auto other = truth;
  other["a_s"].map_name = "singapore-onenorth";
  const auto msg = error_of([&] {
    evaluate({straight("a", 1.0)}, other, {}, [&](const std::string& map) -> const DrivableArea* {
      return map == "boston-seaport" ? &below : nullptr;
    });
  });
  EXPECT_NE(msg.find("no drivable area for map 'singapore-onenorth'"), std::string::npos) << msg;
}

TEST(Evaluate, BadInputsGiveClearErrors) {
  const auto truth = truth_along_x({"a"});
  auto msg = error_of([&] { evaluate({straight("zzz", 0.0)}, truth, {}, nullptr, "p.json"); });
  EXPECT_NE(msg.find("p.json: record 0: token zzz_s is not in the evaluation split"), std::string::npos) << msg;
  msg = error_of([&] { evaluate({straight("a", 0.0, 26)}, truth, {}, nullptr, "p.json"); });
  EXPECT_NE(msg.find("26 modes"), std::string::npos) << msg;
  msg = error_of([&] { evaluate({}, truth, {}, nullptr, "p.json"); });
  EXPECT_NE(msg.find("no predictions"), std::string::npos) << msg;
  msg = error_of([&] { evaluate({straight("a", 0.0), straight("a", 1.0)}, truth, {}, nullptr, "p.json"); });
  EXPECT_NE(msg.find("record 1: token a_s appears more than once"), std::string::npos) << msg;
  auto shortened = truth;
  shortened["a_s"].future_global.pop_back();
  msg = error_of([&] { evaluate({straight("a", 0.0)}, shortened, {}, nullptr, "p.json"); });
  EXPECT_NE(msg.find("the ground truth has 11 future points"), std::string::npos) << msg;
  auto nan = straight("a", 0.0);
  nan.modes[0][2].x = NAN;
  msg = error_of([&] { evaluate({nan}, truth, {}, nullptr, "p.json"); });
  EXPECT_NE(msg.find("not finite"), std::string::npos) << msg;
  EvaluationOptions bad;
  bad.k_to_report = {1, 0};
  EXPECT_NE(bad.validate().find("k_to_report holds 0"), std::string::npos) << bad.validate();
  EXPECT_THROW(evaluate({straight("a", 0.0)}, truth, bad, nullptr, "p.json"), InputError);
  EXPECT_EQ(EvaluationOptions{}.validate(), "");
}

TEST(MissRateName, AsThePythonDevkitFormatsIt) {
  EXPECT_EQ(miss_rate_name(2.0), "MissRateTopK_2");
  EXPECT_EQ(miss_rate_name(2.5), "MissRateTopK_2.5");
}

TEST(WriteMetrics, WritesTheJsonAtomically) {
  const auto dir = testing::temp_dir("write_metrics");
  const auto r = evaluate({straight("a", 1.0)}, truth_along_x({"a"}));
  write_metrics(dir / "METRICS.json", r);
  const auto j = testing::read_json(dir / "METRICS.json");
  EXPECT_EQ(j.at("n"), 1);
  EXPECT_DOUBLE_EQ(j.at("paper").at("minADE_1").get<double>(), 1.0);
  std::filesystem::remove_all(dir);
}

// ---- Against the devkit's compute_metrics (fixtures/devkit_metrics_scene-0103.json) ----

void expect_rows(const std::vector<double>& ours, const nlohmann::json& devkit, const std::string& what) {
  // The devkit's miss rows are numpy booleans (json true / false) before aggregation.
  std::vector<double> theirs;
  for (const auto& v : devkit) theirs.push_back(v.is_boolean() ? (v.get<bool>() ? 1.0 : 0.0) : v.get<double>());
  ASSERT_EQ(ours.size(), theirs.size()) << what;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    EXPECT_NEAR(ours[i], theirs[i], 1e-12 * std::max(1.0, std::abs(theirs[i]))) << what << "[" << i << "]";
  }
}

class DevkitMetrics : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!std::filesystem::exists(testing::helper_reference_path())) {
      GTEST_SKIP() << "shared data absent: " << testing::helper_reference_path();
    }
    fixture_ = testing::read_json(testing::eval_fixture("devkit_metrics_scene-0103.json"));
    // The drivable area from the real map's polygons (what `covernet evaluate` uses): the
    // devkit's raster itself is map data and stays out of the repository.
    const auto map = data::nuscenes::MapExpansion::load(testing::shared_data() / "nuscenes-mini-real",
                                                        "boston-seaport");
    std::vector<DrivablePolygon> polygons;
    for (const auto& e : map.elements(data::nuscenes::MapLayer::kDrivableArea)) {
      for (std::uint32_t i : e.polygons) polygons.push_back({map.polygons()[i].exterior, map.polygons()[i].holes});
    }
    area_ = std::make_unique<PolygonDrivableArea>(std::move(polygons), *devkit_map_extent("boston-seaport"));
    truth_ = testing::helper_ground_truth();
    refs_ = testing::reference_predictions();
  }

  std::vector<Prediction> submission(const std::string& name) const {
    if (refs_.count(name)) return refs_.at(name);
    return testing::synthetic_submission(fixture_.at(name), refs_, fixture_.at("multimode"));
  }

  MetricsReport evaluate_with_map(const std::vector<Prediction>& preds) const {
    return evaluate(preds, truth_, {}, [&](const std::string& map) -> const DrivableArea* {
      return map == "boston-seaport" ? area_.get() : nullptr;
    });
  }

  void expect_devkit(const std::string& name, const MetricsReport& r) const {
    const auto& dk = fixture_.at("submissions").at(name);
    EXPECT_EQ(r.n, dk.at("n").get<std::size_t>());
    const auto& m = dk.at("metrics");
    expect_rows(r.min_ade_k, m.at("MinADEK").at("RowMean"), name + " MinADEK");
    expect_rows(r.min_fde_k, m.at("MinFDEK").at("RowMean"), name + " MinFDEK");
    expect_rows(r.miss_rate_k, m.at("MissRateTopK_2").at("RowMean"), name + " MissRateTopK_2");
    ASSERT_TRUE(r.off_road_rate.has_value());
    expect_rows({*r.off_road_rate}, m.at("OffRoadRate").at("RowMean"), name + " OffRoadRate");
    // The devkit block of our METRICS.json is the devkit's own output.
    const auto ours = r.to_json().at("devkit");
    for (const auto& [metric, value] : m.items()) {
      ASSERT_TRUE(ours.contains(metric)) << metric;
      EXPECT_EQ(ours.at(metric).size(), value.size());
    }
    // The paper's numbers are the devkit's where they coincide.
    expect_rows({r.paper_min_ade_k[0], r.paper_min_ade_k[1], r.paper_min_ade_k[2]}, m.at("MinADEK").at("RowMean"),
                name + " minADE_{1,5,10}");
    EXPECT_NEAR(r.paper_fde_1, m.at("MinFDEK").at("RowMean").at(0).get<double>(), 1e-12);
  }

  nlohmann::json fixture_;
  std::unique_ptr<PolygonDrivableArea> area_;
  GroundTruthByToken truth_;
  std::map<std::string, std::vector<Prediction>> refs_;
};

TEST_F(DevkitMetrics, ReferencePredictions) {
  for (const char* name : {"constant_velocity_heading", "physics_oracle"}) {
    expect_devkit(name, evaluate_with_map(submission(name)));
  }
}

TEST_F(DevkitMetrics, SyntheticMultimodeWithTiesAndFewModes) {
  expect_devkit("multimode", evaluate_with_map(submission("multimode")));
}

TEST_F(DevkitMetrics, OffRoadRateOnTheRealMap) {
  const auto preds = submission("offroad");
  const auto r = evaluate_with_map(preds);
  expect_devkit("offroad", r);
  EXPECT_GT(*r.off_road_rate, 0.1);  // the fixture is discriminating
  // Token by token, the devkit's per-prediction rows.
  const auto& rows = fixture_.at("submissions").at("offroad").at("rows");
  EvaluationOptions o;
  for (const auto& p : preds) {
    const auto row = evaluate_prediction(p, truth_.at(p.token()), o, area_.get());
    const auto& dk = rows.at(p.token());
    EXPECT_DOUBLE_EQ(*row.off_road_rate, dk.at("OffRoadRate").at(0).get<double>()) << p.token();
    expect_rows(row.min_ade_k, dk.at("MinADEK"), p.token() + " MinADEK");
    expect_rows(row.miss_rate_k, dk.at("MissRateTopK_2"), p.token() + " MissRateTopK_2");
  }
}

TEST_F(DevkitMetrics, OurBaselinesScoreAsTheDevkits) {
  const auto samples = testing::read_helper_reference(testing::helper_reference_path());
  for (const char* name : {"constant_velocity_heading", "physics_oracle"}) {
    const auto preds = predict::make_physics_predictor(name)->predict_batch(samples);
    const auto r = evaluate_with_map(preds);
    const auto& m = fixture_.at("submissions").at(name).at("metrics");
    for (std::size_t i = 0; i < 3; ++i) {
      EXPECT_NEAR(r.min_ade_k[i], m.at("MinADEK").at("RowMean").at(i).get<double>(), 1e-9) << name;
      EXPECT_NEAR(r.min_fde_k[i], m.at("MinFDEK").at("RowMean").at(i).get<double>(), 1e-9) << name;
      EXPECT_EQ(r.miss_rate_k[i], m.at("MissRateTopK_2").at("RowMean").at(i).get<double>()) << name;
    }
    EXPECT_EQ(*r.off_road_rate, m.at("OffRoadRate").at("RowMean").at(0).get<double>()) << name;
  }
}

}  // namespace
}  // namespace covernet::eval
