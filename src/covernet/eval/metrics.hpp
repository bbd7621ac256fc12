#pragma once
// Displacement metrics of one prediction against its ground truth, with the nuScenes
// devkit's semantics (nuscenes/eval/prediction/metrics.py at d9de17a) and the CoverNet
// paper's (§4.4). Everything is in the global frame, metres; a ground truth is the T
// future points after the present, oldest first.
//
// "Top k" always means the k most probable modes in predict::modes_by_probability order
// (the devkit's ranking, ties to the later mode); a prediction with fewer than k modes
// uses all of them (devkit desired_number_of_modes: column min(k, M) - 1).

#include <cstddef>
#include <string>
#include <vector>

#include "covernet/predict/prediction.hpp"

namespace covernet::eval {

using predict::Prediction;
using predict::Trajectory;

// Per mode: the mean (devkit mean_distances), max (max_distances) and last
// (final_distances) point-wise L2 distance to `ground_truth`. Throws InputError when a
// mode's T differs from the ground truth's.
std::vector<double> mean_distances(const Prediction& prediction, const Trajectory& ground_truth);
std::vector<double> max_distances(const Prediction& prediction, const Trajectory& ground_truth);
std::vector<double> final_distances(const Prediction& prediction, const Trajectory& ground_truth);

// The devkit's rank_metric_over_top_k_modes(.., "min"): element j is the minimum of
// `per_mode` over the j + 1 most probable modes.
std::vector<double> min_over_top_modes(const std::vector<double>& per_mode,
                                       const std::vector<double>& probabilities);

// The devkit's desired_number_of_modes for one k (k >= 1): top[min(k, M) - 1].
double value_at_k(const std::vector<double>& top, std::size_t k);

// devkit MinADEK / MinFDEK for one k: the smallest mean / final distance among the top k.
double min_ade_k(const Prediction& prediction, const Trajectory& ground_truth, std::size_t k);
double min_fde_k(const Prediction& prediction, const Trajectory& ground_truth, std::size_t k);

// devkit MissRateTopK for one prediction: 1 when every top-k mode has max point-wise
// distance >= tolerance_m (a miss, boundary included), else 0.
double miss_top_k(const Prediction& prediction, const Trajectory& ground_truth, std::size_t k,
                  double tolerance_m);

// The paper's hit (§4.4 HitRate_{k,d}): 1 when some top-k mode has max point-wise
// distance <= distance_m (boundary included, so a mode at exactly d is both a devkit
// miss and a paper hit), else 0.
double hit_top_k(const Prediction& prediction, const Trajectory& ground_truth, std::size_t k,
                 double distance_m);

// The paper's FDE: the final distance of the most probable mode (= devkit MinFDEK at k=1).
double fde_most_probable(const Prediction& prediction, const Trajectory& ground_truth);

}  // namespace covernet::eval
