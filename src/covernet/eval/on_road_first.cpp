#include "covernet/eval/on_road_first.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "covernet/core/error.hpp"

namespace covernet::eval {

std::string OnRoadFirstOptions::validate() const {
  if (const std::string problem = off_road.validate(); !problem.empty()) return "off_road." + problem;
  return "";
}

OnRoadFirstResult on_road_first(const predict::Prediction& prediction, const DrivableArea& area,
                                const OnRoadFirstOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty()) {
    throw std::invalid_argument("OnRoadFirstOptions." + problem);
  }
  predict::validate(prediction, {.max_modes = 0, .timesteps = 0});
  OnRoadFirstResult result;
  std::vector<std::size_t> on, off;  // mode indices, most probable first
  const std::size_t wanted = options.keep == 0 ? prediction.num_modes() : options.keep;
  for (std::size_t i : predict::modes_by_probability(prediction.probabilities)) {
    if (on.size() == wanted) break;
    ++result.tested;
    (mode_off_road(prediction.modes[i], area, options.off_road) ? off : on).push_back(i);
  }
  result.off_road = off.size();
  if (on.empty() || (off.empty() && options.keep == 0)) {
    result.prediction = prediction;
    return result;
  }
  double sum = 0.0;
  for (std::size_t i : on) sum += prediction.probabilities[i];
  predict::Prediction& out = result.prediction;
  out.instance_token = prediction.instance_token;
  out.sample_token = prediction.sample_token;
  for (std::size_t i : on) {
    out.modes.push_back(prediction.modes[i]);
    // On-road modes may all have probability 0 (a model can say so); then they share it.
    out.probabilities.push_back(sum > 0.0 ? prediction.probabilities[i] / sum : 1.0 / static_cast<double>(on.size()));
  }
  const std::size_t fill = std::min(off.size(), wanted - on.size());
  for (std::size_t k = fill; k-- > 0;) {  // least probable first: see the header
    out.modes.push_back(prediction.modes[off[k]]);
    out.probabilities.push_back(0.0);
  }
  return result;
}

namespace {

class OnRoadFirstPredictor final : public predict::Predictor {
 public:
  OnRoadFirstPredictor(std::unique_ptr<predict::Predictor> inner, DrivableAreaLookup areas, OnRoadFirstOptions options)
      : inner_(std::move(inner)), areas_(std::move(areas)), options_(std::move(options)) {
    if (!inner_) throw std::invalid_argument("make_on_road_first_predictor: no predictor");
    if (!areas_) throw std::invalid_argument("make_on_road_first_predictor: no drivable-area lookup");
    if (const std::string problem = options_.validate(); !problem.empty()) {
      throw std::invalid_argument("OnRoadFirstOptions." + problem);
    }
  }

  std::string name() const override { return inner_->name(); }

  predict::Prediction predict(const data::AgentSample& sample) const override {
    return conditioned(sample, inner_->predict(sample));
  }

  std::vector<predict::Prediction> predict_batch(std::span<const data::AgentSample> samples) const override {
    std::vector<predict::Prediction> out = inner_->predict_batch(samples);
    if (out.size() != samples.size()) {
      throw std::logic_error("predictor " + inner_->name() + ": " + std::to_string(out.size()) + " predictions for " +
                             std::to_string(samples.size()) + " samples");
    }
    for (std::size_t i = 0; i < out.size(); ++i) out[i] = conditioned(samples[i], std::move(out[i]));
    return out;
  }

 private:
  predict::Prediction conditioned(const data::AgentSample& sample, predict::Prediction p) const {
    const DrivableArea* area = areas_(sample.map_name);
    if (area == nullptr) return p;
    return on_road_first(p, *area, options_).prediction;
  }

  std::unique_ptr<predict::Predictor> inner_;
  DrivableAreaLookup areas_;
  OnRoadFirstOptions options_;
};

}  // namespace

std::unique_ptr<predict::Predictor> make_on_road_first_predictor(std::unique_ptr<predict::Predictor> inner,
                                                                 DrivableAreaLookup areas,
                                                                 OnRoadFirstOptions options) {
  return std::make_unique<OnRoadFirstPredictor>(std::move(inner), std::move(areas), std::move(options));
}

int modes_before_on_road_ranking(bool on_road_first, int top) {
  return on_road_first ? std::numeric_limits<int>::max() : top;
}

std::unique_ptr<predict::Predictor> with_on_road_ranking(std::unique_ptr<predict::Predictor> inner,
                                                         bool on_road_first, int top, DrivableAreaLookup areas) {
  if (!on_road_first) return inner;
  if (top < 1) throw std::invalid_argument("with_on_road_ranking: top = " + std::to_string(top) + ", must be >= 1");
  OnRoadFirstOptions options;
  options.keep = static_cast<std::size_t>(top);
  return make_on_road_first_predictor(std::move(inner), std::move(areas), options);
}

}  // namespace covernet::eval
