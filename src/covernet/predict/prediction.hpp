#pragma once
// A multimodal prediction for one agent at one sample, as the nuScenes prediction
// challenge exchanges it (nuscenes/eval/prediction/data_classes.py): M modes of T
// points in the GLOBAL frame (x, y, metres), T = 12 at 2 Hz for 6 s, the present
// excluded, plus one probability per mode.
//
// Coordinates are doubles, not float32 like trajectory sets: global coordinates reach
// thousands of metres, where float32 keeps only about 0.1 mm and the devkit computes
// in float64.

#include <cstddef>
#include <string>
#include <vector>

#include "covernet/geometry/pose2.hpp"

namespace covernet::predict {

// T points, oldest first, global frame, metres.
using Trajectory = std::vector<geometry::Vec2>;

// The challenge's limit on modes per submitted prediction (data_classes.py,
// MAX_NUMBER_OF_MODES).
inline constexpr std::size_t kMaxSubmissionModes = 25;

struct Prediction {
  std::string instance_token;
  std::string sample_token;
  std::vector<Trajectory> modes;     // [M][T], global frame
  std::vector<double> probabilities;  // [M]; ranked by value, need not sum to 1

  std::string token() const { return instance_token + "_" + sample_token; }
  std::size_t num_modes() const { return modes.size(); }
  // T of the first mode (0 when there is none); validate() checks all agree.
  std::size_t num_timesteps() const { return modes.empty() ? 0 : modes.front().size(); }
};

struct PredictionChecks {
  // Most modes allowed; the challenge's 25 by default, 0 for no limit (a model's raw
  // output before keep_most_probable).
  std::size_t max_modes = kMaxSubmissionModes;
  // Points per mode required; 0 accepts any T >= 1 (all modes must still agree).
  std::size_t timesteps = 12;
};

// Checks what the devkit's Prediction.is_valid checks (3-d [M, T, 2] modes, one
// probability per mode, M <= 25) and what it silently lets through: M >= 1, every mode
// of the same T (and T == checks.timesteps when set), finite coordinates, finite and
// non-negative probabilities with a positive sum (so that they sum to 1 once
// normalised). Throws InputError located at `where` (file) and the record's token.
void validate(const Prediction& prediction, const PredictionChecks& checks = {},
              const std::string& where = "");

// The probabilities divided by their sum. Throws InputError when the sum is not
// positive and finite.
std::vector<double> normalized_probabilities(const Prediction& prediction);

// Mode indices from most to least probable, ordered exactly as the devkit ranks them
// (metrics.py rank_metric_over_top_k_modes: np.flip(np.argsort(p))). numpy's argsort is
// an insertion sort, hence stable, for up to 16 elements, so among equal probabilities
// the LATER mode ranks first. We apply that rule for any M (numpy's order of ties
// beyond 16 elements is an implementation detail of its introsort).
std::vector<std::size_t> modes_by_probability(const std::vector<double>& probabilities);

// The k most probable modes (chosen in modes_by_probability order, kept in their
// original relative order so that ties rank as before) with their probabilities
// renormalised to sum to 1; all of them when k >= M. For turning a model's many modes
// (e.g. CoverNet's 2206) into a submission of at most 25.
Prediction keep_most_probable(const Prediction& prediction, std::size_t k);

}  // namespace covernet::predict
