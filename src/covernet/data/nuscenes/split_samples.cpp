#include "covernet/data/nuscenes/split_samples.hpp"

#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/core/even_spread.hpp"
#include "covernet/data/nuscenes/split.hpp"

namespace covernet::data::nuscenes {

SplitSamples samples_with_full_future(const PredictHelper& helper, std::span<const std::string> tokens,
                                      int horizon_points) {
  SplitSamples out;
  out.tokens = tokens.size();
  AgentSampleOptions options;
  options.future_s = horizon_points / 2.0;  // nuScenes keyframes: 2 Hz
  const auto horizon = static_cast<std::size_t>(horizon_points);
  for (const std::string& token : tokens) {
    AgentSample sample = helper.agent_sample(token, options);
    if (sample.future_agent.size() < horizon) {
      ++out.short_future;
      continue;
    }
    sample.future_agent.resize(horizon);
    sample.future_global.resize(horizon);
    for (const auto& p : sample.future_agent) {
      if (!std::isfinite(p.x) || !std::isfinite(p.y)) {
        throw InputError(located(token, "future coordinate is not finite"));
      }
    }
    out.samples.push_back(std::move(sample));
  }
  return out;
}

SplitSamples load_split_samples(const Tables& tables, const std::string& split, int horizon_points,
                                std::size_t max_samples, const DerivedSplits& derived) {
  const PredictionSplit s = load_prediction_split(tables.dataroot(), split, derived);
  const PredictHelper helper(tables);
  SplitSamples out = samples_with_full_future(helper, s.tokens, horizon_points);
  // An even spread over the split, not its first samples (split files list tokens scene
  // by scene).
  out.samples = even_spread(std::move(out.samples), max_samples);
  return out;
}

}  // namespace covernet::data::nuscenes
