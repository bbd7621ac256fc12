#include "covernet/eval/run_predictor.hpp"

#include <algorithm>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/eval/metrics.hpp"

namespace covernet::eval {

std::string PredictOptions::validate() const {
  if (batch_size == 0) return "batch_size = 0: must be >= 1";
  if (top_modes > predict::kMaxSubmissionModes) {
    return "top_modes = " + std::to_string(top_modes) + ": must be <= " +
           std::to_string(predict::kMaxSubmissionModes) + " (the submission's limit; 0: all)";
  }
  return "";
}

std::vector<predict::Prediction> predict_samples(const predict::Predictor& predictor,
                                                 std::span<const data::AgentSample> samples,
                                                 const PredictOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty()) throw InputError("PredictOptions." + problem);
  std::vector<predict::Prediction> predictions;
  predictions.reserve(samples.size());
  Progress progress(options.label, samples.size(), options.show_progress);
  for (std::size_t i = 0; i < samples.size(); i += options.batch_size) {
    const std::size_t n = std::min(options.batch_size, samples.size() - i);
    for (auto& p : predictor.predict_batch(samples.subspan(i, n))) {
      predictions.push_back(options.top_modes > 0 ? predict::keep_most_probable(p, options.top_modes) : std::move(p));
    }
    progress.update(i + n);
    if (options.after_batch) options.after_batch(predictions.size());
  }
  return predictions;
}

GroundTruthByToken ground_truth_of(std::span<const data::AgentSample> samples, std::size_t timesteps) {
  GroundTruthByToken truth;
  for (const data::AgentSample& s : samples) {
    const std::size_t n = timesteps == 0 ? s.future_global.size() : std::min(timesteps, s.future_global.size());
    truth[s.token()] = {predict::Trajectory(s.future_global.begin(), s.future_global.begin() + n), s.map_name};
  }
  return truth;
}

DrivableAreaCache::DrivableAreaCache(std::filesystem::path dataroot, std::string how_to_skip)
    : dataroot_(std::move(dataroot)), how_to_skip_(std::move(how_to_skip)) {}

const DrivableArea* DrivableAreaCache::get(const std::string& map_name) {
  auto& slot = areas_[map_name];
  if (!slot) slot = load_tiled_drivable_area(dataroot_, map_name, how_to_skip_);
  return slot.get();
}

DrivableAreaLookup DrivableAreaCache::lookup() {
  return [this](const std::string& map_name) { return get(map_name); };
}

std::string ScoreOptions::validate() const {
  if (std::string problem = predict.validate(); !problem.empty()) return "predict." + problem;
  if (hit_k_max > evaluation.max_modes) {
    return "hit_k_max = " + std::to_string(hit_k_max) + ": must be <= " + std::to_string(evaluation.max_modes);
  }
  return "";
}

PredictorScore score_predictor(const predict::Predictor& predictor, std::span<const data::AgentSample> samples,
                               const ScoreOptions& options, const DrivableAreaLookup& drivable_areas) {
  if (const std::string problem = options.validate(); !problem.empty()) throw InputError("ScoreOptions." + problem);
  PredictorScore score;
  score.predictions = predict_samples(predictor, samples, options.predict);
  const GroundTruthByToken truth = ground_truth_of(samples, options.evaluation.timesteps);
  score.report = evaluate(score.predictions, truth, options.evaluation, drivable_areas, options.where);
  if (options.hit_k_max > 0) {
    score.hit_rate_by_k = hit_rate_by_k(score.predictions, truth, options.hit_k_max,
                                        options.evaluation.paper_hit_distance_m);
  }
  return score;
}

}  // namespace covernet::eval
