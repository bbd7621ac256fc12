#pragma once
// Candidate futures for building trajectory sets: the agent-frame futures of a split's
// agents, and their present kinematic states, as flat float32 arrays ready for .npy.
//
//  futures: [N, horizon, 2] agent frame (+y ahead, +x right), m, oldest first;
//  states:  [N, 3] = (speed m/s, longitudinal acceleration m/s^2, yaw rate rad/s) at the
//           present: the devkit's velocity, acceleration (change of speed, hence
//           longitudinal) and heading change rate. Where the devkit gives NaN the state
//           holds 0 (the candidate sampler's "unknown" is "at rest / steady"); the count
//           of such entries is reported per column so that nothing is silent.
// An agent whose future is shorter than `horizon` points (a track ending early) is
// left out and counted in `skipped_short`.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "covernet/data/nuscenes/predict_helper.hpp"

namespace covernet::data::nuscenes {

struct FutureSetOptions {
  std::size_t horizon = 12;    // points after the present (12 at 2 Hz = 6 s)
  double future_s = 6.0;       // seconds asked of the helper
  double max_time_diff_s = 1.5;
  bool show_progress = false;
  // Keep only agents on these maps (empty: any) and none on those: held-out places.
  std::vector<std::string> only_maps, except_maps;
  std::string validate() const;
};

struct SplitFutures {
  std::vector<std::string> tokens;   // the N agents kept, in split order
  std::vector<float> futures;        // N * horizon * 2
  std::vector<float> states;         // N * 3
  std::size_t horizon = 0;
  std::size_t skipped_short = 0;
  std::size_t skipped_map = 0;  // left out by only_maps / except_maps
  std::array<std::size_t, 3> unknown_states{};  // NaN -> 0 per column
};

SplitFutures collect_futures(const PredictHelper& helper, const std::vector<std::string>& tokens,
                             const FutureSetOptions& options = {});

}  // namespace covernet::data::nuscenes
