#pragma once
// A whole evaluation: every prediction of a submission against its ground truth, each
// metric aggregated over predictions like the devkit's compute_metrics with the
// predict_2020_icra.json config (MinFDEK, MinADEK, MissRateTopK with k = 1, 5, 10 and
// tolerance 2 m, OffRoadRate; aggregator RowMean = mean over predictions), plus the
// paper's numbers (minADE_{1,5,10,15}, FDE of the most probable mode, HitRate_{5,2m}).
//
// METRICS.json:
//   {"n": N,
//    "devkit": {"MinFDEK": {"RowMean": [..]}, "MinADEK": {"RowMean": [..]},
//               "MissRateTopK_2": {"RowMean": [..]}, "OffRoadRate": {"RowMean": [x]}},
//    "paper": {"minADE_1": .., "minADE_5": .., "minADE_10": .., "minADE_15": ..,
//              "FDE_1": .., "HitRate_5_2m": ..}}
// The "devkit" block is exactly what compute_metrics writes (same names and k order);
// OffRoadRate is left out when no drivable area was given.

#include <filesystem>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/eval/off_road.hpp"
#include "covernet/predict/prediction.hpp"

namespace covernet::eval {

struct EvaluationOptions {
  // devkit config predict_2020_icra.json.
  std::vector<std::size_t> k_to_report = {1, 5, 10};
  double miss_tolerance_m = 2.0;
  // The paper's table (§4.4).
  std::vector<std::size_t> paper_ade_k = {1, 5, 10, 15};
  std::size_t paper_hit_k = 5;
  double paper_hit_distance_m = 2.0;
  // Points per mode and ground truth (6 s at 2 Hz), and the submission's mode limit.
  std::size_t timesteps = 12;
  std::size_t max_modes = predict::kMaxSubmissionModes;
  OffRoadOptions off_road;

  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

// What the evaluation needs to know about one token: the devkit helper's
// get_future_for_agent(instance, sample, 6, in_agent_frame=False) and the map's name
// (get_map_name_from_sample_token), for OffRoadRate.
struct GroundTruth {
  predict::Trajectory future_global;
  std::string map_name;
};

// token "<instance>_<sample>" -> its ground truth: the evaluation split.
using GroundTruthByToken = std::map<std::string, GroundTruth>;

// The drivable area of a map by name; nullptr (or throwing InputError) for a map it does
// not know.
using DrivableAreaLookup = std::function<const DrivableArea*(const std::string& map_name)>;

// One prediction's row, before aggregation (the devkit's containers[metric][i]).
struct PredictionMetrics {
  std::vector<double> min_ade_k, min_fde_k, miss_rate_k;  // per options.k_to_report
  std::optional<double> off_road_rate;
  std::vector<double> paper_min_ade_k;                    // per options.paper_ade_k
  double paper_fde_1 = 0.0;
  double paper_hit = 0.0;
};

PredictionMetrics evaluate_prediction(const predict::Prediction& prediction, const GroundTruth& truth,
                                      const EvaluationOptions& options,
                                      const DrivableArea* drivable_area = nullptr);

struct MetricsReport {
  std::size_t n = 0;
  EvaluationOptions options;
  // RowMean over predictions, per k as in options.
  std::vector<double> min_ade_k, min_fde_k, miss_rate_k;
  std::optional<double> off_road_rate;
  std::vector<double> paper_min_ade_k;
  double paper_fde_1 = 0.0;
  double paper_hit_rate = 0.0;

  // The METRICS.json object above.
  nlohmann::ordered_json to_json() const;
};

// The devkit's name for the miss rate: "MissRateTopK_" + tolerance as Python formats the
// config's number (2 -> "MissRateTopK_2", 2.5 -> "MissRateTopK_2.5").
std::string miss_rate_name(double tolerance_m);

// Evaluates every prediction (in order; the devkit evaluates exactly the predictions
// given, so tokens of the split that a submission lacks are not counted). Throws
// InputError located at `where` (the submission's file) naming the record and token for:
// a token not in `truth`, a prediction that fails validate() (shape, NaN, > max_modes),
// a ground truth with other than options.timesteps points, a map the lookup does not
// know, and an empty submission. With `drivable_areas` empty, OffRoadRate is not
// computed.
MetricsReport evaluate(const std::vector<predict::Prediction>& predictions, const GroundTruthByToken& truth,
                       const EvaluationOptions& options = {},
                       const DrivableAreaLookup& drivable_areas = nullptr, const std::string& where = "");

// The paper's HitRate_{k, d} (Fig. 6) for k = 1 .. k_max: the fraction of predictions with
// some top-k mode within max point-wise distance d of the ground truth (metrics.hpp
// hit_top_k). InputError for a prediction without ground truth.
std::vector<double> hit_rate_by_k(const std::vector<predict::Prediction>& predictions, const GroundTruthByToken& truth,
                                  std::size_t k_max, double distance_m);

void write_metrics(const std::filesystem::path& path, const MetricsReport& report);

}  // namespace covernet::eval
