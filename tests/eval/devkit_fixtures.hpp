#pragma once
// Test support: the devkit numbers of fixtures/ (made by fixtures/make_devkit_fixtures.py)
// and the submissions they were computed on.

#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "../predict/helper_reference.hpp"
#include "covernet/eval/evaluate.hpp"
#include "covernet/eval/off_road.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/predict/submission.hpp"

namespace covernet::testing {

inline std::filesystem::path eval_fixture(const std::string& name) {
  return std::filesystem::path(COVERNET_SOURCE_DIR) / "tests/eval/fixtures" / name;
}

inline nlohmann::json read_json(const std::filesystem::path& path) {
  return nlohmann::json::parse(io::read_file(path));
}

// The devkit's drivable-area mask of boston-seaport, cropped to where the fixture
// submissions are tested. A pixel outside the crop but inside the full mask is a test
// bug (the crop was meant to cover every tested point), reported as an exception.
class CroppedDevkitMask final : public eval::DrivableArea {
 public:
  explicit CroppedDevkitMask(const nlohmann::json& j)
      : row0_(j.at("row0").get<std::int64_t>()),
        col0_(j.at("col0").get<std::int64_t>()),
        rows_(j.at("rows").get<std::int64_t>()),
        cols_(j.at("cols").get<std::int64_t>()),
        full_rows_(j.at("mask_shape").at(0).get<std::int64_t>()),
        full_cols_(j.at("mask_shape").at(1).get<std::int64_t>()),
        on_(static_cast<std::size_t>(rows_ * cols_), false) {
    const auto& runs = j.at("row_runs");
    for (std::int64_t r = 0; r < rows_; ++r) {
      const auto& row = runs.at(static_cast<std::size_t>(r));
      for (std::size_t i = 0; i + 1 < row.size(); i += 2) {
        const auto start = row[i].get<std::int64_t>(), length = row[i + 1].get<std::int64_t>();
        for (std::int64_t c = start; c < start + length; ++c) on_[static_cast<std::size_t>(r * cols_ + c)] = true;
      }
    }
  }

  bool contains(double x_m, double y_m) const override {
    const eval::MaskPixel px = eval::devkit_mask_pixel(x_m, y_m);
    if (px.row < 0 || px.col < 0 || px.row >= full_rows_ || px.col >= full_cols_) return false;
    const std::int64_t r = px.row - row0_, c = px.col - col0_;
    if (r < 0 || c < 0 || r >= rows_ || c >= cols_) throw std::logic_error("tested pixel outside the fixture crop");
    return on_[static_cast<std::size_t>(r * cols_ + c)];
  }

  std::size_t drivable_pixels() const { return static_cast<std::size_t>(std::count(on_.begin(), on_.end(), true)); }

 private:
  std::int64_t row0_, col0_, rows_, cols_, full_rows_, full_cols_;
  std::vector<bool> on_;
};

// The fixture's synthetic submissions ("multimode", "offroad"): token i of the
// reference file gets the first 1 + i % 6 modes, base model + offset.
inline std::vector<predict::Prediction> synthetic_submission(
    const nlohmann::json& rule, const std::map<std::string, std::vector<predict::Prediction>>& refs,
    const nlohmann::json& multimode_rule) {
  const auto bases = multimode_rule.at("bases").get<std::vector<std::string>>();
  const auto probabilities = multimode_rule.at("probabilities").get<std::vector<double>>();
  const auto offsets = rule.at("offsets_m");
  const auto& order = refs.at("constant_velocity_heading");
  std::map<std::string, std::map<std::string, const predict::Prediction*>> by_token;
  for (const auto& [name, preds] : refs)
    for (const auto& p : preds) by_token[name][p.token()] = &p;
  std::vector<predict::Prediction> out;
  for (std::size_t i = 0; i < order.size(); ++i) {
    predict::Prediction p;
    p.instance_token = order[i].instance_token;
    p.sample_token = order[i].sample_token;
    for (std::size_t j = 0; j < 1 + i % 6; ++j) {
      predict::Trajectory mode = by_token.at(bases[j]).at(p.token())->modes.at(0);
      const double dx = offsets.at(j).at(0).get<double>(), dy = offsets.at(j).at(1).get<double>();
      for (auto& v : mode) v = {v.x + dx, v.y + dy};
      p.modes.push_back(std::move(mode));
      p.probabilities.push_back(probabilities.at(j));
    }
    out.push_back(std::move(p));
  }
  return out;
}

inline std::map<std::string, std::vector<predict::Prediction>> reference_predictions() {
  std::map<std::string, std::vector<predict::Prediction>> refs;
  for (const char* model : {"constant_velocity_heading", "physics_oracle"}) {
    refs[model] = predict::read_submission(shared_data() / "reference" /
                                           (std::string("predictions_") + model + "_scene-0103.json"));
  }
  return refs;
}

// The evaluation split of scene-0103 from the helper reference.
inline eval::GroundTruthByToken helper_ground_truth() {
  eval::GroundTruthByToken truth;
  for (const auto& s : read_helper_reference(helper_reference_path())) {
    truth[s.token()] = {s.future_global, s.map_name};
  }
  return truth;
}

}  // namespace covernet::testing
