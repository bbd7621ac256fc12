#pragma once
// "Run a predictor over agents and score it", the one home of it: `covernet predict` /
// `covernet evaluate`, the trainer's validation and the experiment's evaluation stage all
// call these, so that they see the same agents, the same ground truth and the same
// metrics.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "covernet/data/agent_sample.hpp"
#include "covernet/eval/evaluate.hpp"
#include "covernet/eval/tiled_drivable_area.hpp"
#include "covernet/predict/predictor.hpp"

namespace covernet::eval {

struct PredictOptions {
  std::size_t batch_size = 32;  // samples per predict_batch call (learned models batch)
  std::size_t top_modes = 0;    // keep the most probable (predict::keep_most_probable); 0: all
  bool show_progress = true;
  std::string label = "predict";  // of the progress line
  // Called after each batch with the number of predictions made so far (e.g. a test's
  // interruption); empty: nothing.
  std::function<void(std::size_t done)> after_batch;

  std::string validate() const;  // empty when usable
};

// The predictions of `predictor` for `samples`, in sample order.
std::vector<predict::Prediction> predict_samples(const predict::Predictor& predictor,
                                                 std::span<const data::AgentSample> samples,
                                                 const PredictOptions& options);

// The ground truth of each sample (the devkit's get_future_for_agent in the global frame,
// and the map name): its first `timesteps` future points (0: all of them).
GroundTruthByToken ground_truth_of(std::span<const data::AgentSample> samples, std::size_t timesteps);

// The drivable areas of a dataroot's maps, each loaded (load_tiled_drivable_area) when
// first asked for and kept. `how_to_skip` ends the message of a map that cannot be loaded.
class DrivableAreaCache {
 public:
  DrivableAreaCache(std::filesystem::path dataroot, std::string how_to_skip);
  const DrivableArea* get(const std::string& map_name);
  // A lookup for evaluate() that refers to this cache (which must outlive it).
  DrivableAreaLookup lookup();

 private:
  std::filesystem::path dataroot_;
  std::string how_to_skip_;
  std::map<std::string, std::unique_ptr<TiledDrivableArea>> areas_;
};

struct PredictorScore {
  std::vector<predict::Prediction> predictions;
  MetricsReport report;
  // The paper's HitRate_{k, d} for k = 1 .. hit_k_max (Fig. 6), d = paper_hit_distance_m.
  std::vector<double> hit_rate_by_k;
};

struct ScoreOptions {
  PredictOptions predict;
  EvaluationOptions evaluation;  // its timesteps cut the ground truth
  std::size_t hit_k_max = 0;     // 0: no hit_rate_by_k
  std::string where = "predictions";  // names the predictions in messages

  std::string validate() const;  // empty when usable
};

// predict_samples, then evaluate() against ground_truth_of(samples), then HitRate by k.
// With `drivable_areas` empty, OffRoadRate is not computed.
PredictorScore score_predictor(const predict::Predictor& predictor, std::span<const data::AgentSample> samples,
                               const ScoreOptions& options, const DrivableAreaLookup& drivable_areas = nullptr);

}  // namespace covernet::eval
