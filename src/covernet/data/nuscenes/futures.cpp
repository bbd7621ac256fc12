#include "covernet/data/nuscenes/futures.hpp"

#include <algorithm>
#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"

namespace covernet::data::nuscenes {

std::string FutureSetOptions::validate() const {
  if (horizon == 0) return "horizon = 0: must be >= 1 point";
  if (!(future_s > 0.0) || !std::isfinite(future_s)) return "future_s = " + std::to_string(future_s) + ": must be > 0 seconds";
  if (static_cast<double>(horizon) > 2.0 * future_s) {
    return "horizon = " + std::to_string(horizon) + ": more points than int(2 * future_s) = " +
           std::to_string(static_cast<int>(2.0 * future_s)) + " that nuScenes' 2 Hz gives";
  }
  if (!(max_time_diff_s > 0.0)) return "max_time_diff_s = " + std::to_string(max_time_diff_s) + ": must be > 0";
  return "";
}

SplitFutures collect_futures(const PredictHelper& helper, const std::vector<std::string>& tokens,
                             const FutureSetOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty()) {
    throw InputError("FutureSetOptions: " + problem);
  }
  AgentSampleOptions sample_options;
  sample_options.past_s = 0.0;  // futures and present kinematics only
  sample_options.future_s = options.future_s;
  sample_options.max_time_diff_s = options.max_time_diff_s;
  SplitFutures out;
  out.horizon = options.horizon;
  Progress progress("futures", tokens.size(), options.show_progress);
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const AgentSample s = helper.agent_sample(tokens[i], sample_options);
    progress.update(i + 1);
    const auto listed = [&](const std::vector<std::string>& maps) {
      return std::find(maps.begin(), maps.end(), s.map_name) != maps.end();
    };
    if ((!options.only_maps.empty() && !listed(options.only_maps)) || listed(options.except_maps)) {
      ++out.skipped_map;
      continue;
    }
    if (s.future_agent.size() < options.horizon) {
      ++out.skipped_short;
      continue;
    }
    out.tokens.push_back(tokens[i]);
    for (std::size_t t = 0; t < options.horizon; ++t) {
      out.futures.push_back(static_cast<float>(s.future_agent[t].x));
      out.futures.push_back(static_cast<float>(s.future_agent[t].y));
    }
    const std::optional<double> state[3] = {s.speed_mps, s.acceleration_mps2, s.heading_change_rate_radps};
    for (int c = 0; c < 3; ++c) {
      const bool known = state[c] && std::isfinite(*state[c]);
      out.unknown_states[c] += !known;
      out.states.push_back(known ? static_cast<float>(*state[c]) : 0.0f);
    }
  }
  progress.finish();
  return out;
}

}  // namespace covernet::data::nuscenes
