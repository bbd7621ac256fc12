#pragma once
// The agent samples a model trains on or is scored on: those of a prediction split with a
// full future of `horizon_points` points (the challenge's splits hold only such agents;
// a synthetic or hand-made split may not). Shared by training, `covernet predict` and
// the experiment's evaluation, so that all three see the same agents.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

#include "covernet/data/agent_sample.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"

namespace covernet::data::nuscenes {

struct SplitSamples {
  std::vector<AgentSample> samples;
  std::size_t tokens = 0;        // tokens looked at
  std::size_t short_future = 0;  // left out: fewer than horizon_points future points
};

// The samples of `tokens` (in order) with at least `horizon_points` future points, their
// futures cut to that many. InputError naming the token for a non-finite future point.
SplitSamples samples_with_full_future(const PredictHelper& helper, std::span<const std::string> tokens,
                                      int horizon_points);

// The samples of split `split` with a full future, in split order; with max_samples > 0
// and more eligible samples than that, an even spread of max_samples of them (eligible
// sample floor(i*n/max) for i = 0..max-1, core/even_spread.hpp). `derived`: the splits a
// config defines (split.hpp), looked up first.
SplitSamples load_split_samples(const Tables& tables, const std::string& split, int horizon_points,
                                std::size_t max_samples, const DerivedSplits& derived = {});

}  // namespace covernet::data::nuscenes
