#include "covernet/trajset/speed_conditioned_set.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <numeric>

#include "covernet/core/error.hpp"
#include "covernet/trajset/detail/profile_table.hpp"
#include "covernet/trajset/detail/support.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/refine_to_means.hpp"

namespace covernet::trajset {

namespace {

std::string check_edges(const std::vector<double>& edges, const std::string& field) {
  for (std::size_t i = 0; i < edges.size(); ++i) {
    const double e = edges[i];
    if (!(e > 0.0) || !std::isfinite(e)) return detail::invalid_field(field, e, "every edge must be finite and > 0");
    if (i > 0 && !(e > edges[i - 1])) {
      return detail::invalid_field(field + "[" + std::to_string(i) + "]", e, "edges must be strictly increasing");
    }
  }
  return "";
}

// Interior edges at the speed quantiles i/n, i = 1..n-1 (numpy's linear rule), repeats
// and edges at 0 dropped.
std::vector<double> quantile_edges(std::span<const float> speeds, std::size_t n) {
  std::vector<double> sorted(speeds.begin(), speeds.end());
  std::sort(sorted.begin(), sorted.end());
  std::vector<double> edges;
  for (std::size_t i = 1; i < n; ++i) {
    const double e = quantile_linear(sorted, static_cast<double>(i) / static_cast<double>(n));
    if (e > 0.0 && (edges.empty() || e > edges.back())) edges.push_back(e);
  }
  return edges;
}

// Drops edges until every bin's own range holds at least min_count of `speeds`: sweeping
// up from 0 m/s, a thin bin joins the next faster one until together they hold enough;
// a thin remainder at the top joins the bin below it. (Merging each thin bin into its
// lower neighbour instead would let one bin swallow a run of thin ones above it.)
std::vector<double> merge_thin_bins(const std::vector<double>& edges, std::span<const float> speeds,
                                    std::size_t min_count) {
  std::vector<std::size_t> counts(edges.size() + 1, 0);
  for (float v : speeds) ++counts[bin_of_speed(edges, v)];
  std::vector<double> kept;
  std::size_t pending = 0;  // candidates of the bin being gathered
  for (std::size_t b = 0; b < counts.size(); ++b) {
    pending += counts[b];
    if (b < edges.size() && pending >= min_count) {
      kept.push_back(edges[b]);
      pending = 0;
    }
  }
  if (pending < min_count && !kept.empty()) kept.pop_back();
  return kept;
}

// One bin's set from the candidates at `members`.
DynamicSet build_bin(const TrajectorySet& candidates, std::span<const float> speeds,
                     const std::vector<std::size_t>& members, const std::vector<ControlProfile>& profiles,
                     const SpeedConditionedOptions& options) {
  const TrajectorySet mine = candidates.subset(members);
  std::vector<float> my_speeds(members.size());
  for (std::size_t i = 0; i < members.size(); ++i) my_speeds[i] = speeds[members[i]];
  DynamicSetModel model = options.hybrid.dynamic.model;
  model.bicycle.horizon = candidates.horizon();
  if (options.family == BinFamily::kFixed) {
    FixedCoverOptions fo;
    fo.epsilon_m = options.epsilon_m;
    fo.min_gain = options.min_gain;
    fo.show_progress = false;
    DynamicSet set;
    set.model = model;
    set.hybrid = true;  // a fixed part only: the hybrid layout with no profiles
    set.epsilon_m = options.epsilon_m;
    std::vector<std::size_t> chosen = greedy_cover(mine, fo).chosen;
    if (chosen.empty()) {  // min_gain stopped before the first pick: keep that pick
      fo.min_gain = 1;
      chosen = {greedy_cover(mine, fo).chosen.front()};
    }
    set.fixed = mine.subset(chosen);
    if (options.refine_iterations > 0) {
      set.fixed = refine_to_means(set.fixed, mine, options.epsilon_m, options.refine_iterations);
    }
    return set;
  }
  HybridSetOptions ho = options.hybrid;
  ho.dynamic.epsilon_m = options.epsilon_m;
  ho.dynamic.model = model;
  ho.dynamic.show_progress = false;
  return build_hybrid_set(mine, my_speeds, profiles, ho).set;
}

}  // namespace

std::optional<BinFamily> parse_bin_family(std::string_view text) {
  if (text == "fixed") return BinFamily::kFixed;
  if (text == "hybrid") return BinFamily::kHybrid;
  return std::nullopt;
}

std::string_view bin_family_name(BinFamily family) { return family == BinFamily::kFixed ? "fixed" : "hybrid"; }

SpeedConditionedSet SpeedConditionedSet::from_dynamic_set(DynamicSet set) {
  SpeedConditionedSet out;
  out.family = set.profiles.empty() ? BinFamily::kFixed : BinFamily::kHybrid;
  out.epsilon_m = set.epsilon_m;
  out.bins.push_back(std::move(set));
  return out;
}

std::string SpeedConditionedSet::validate() const {
  if (const std::string p = check_edges(edges_mps, "edges_mps"); !p.empty()) return p;
  if (bins.size() != edges_mps.size() + 1) {
    return "bins: " + std::to_string(bins.size()) + " sets for " + std::to_string(edges_mps.size()) +
           " interior edges (there must be one more set than edges)";
  }
  for (std::size_t b = 0; b < bins.size(); ++b) {
    const std::string field = "bins[" + std::to_string(b) + "]";
    if (bins[b].size() == 0) return field + ": holds no elements";
    if (const std::string p = bins[b].model.validate(); !p.empty()) return field + ".model: " + p;
    if (bins[b].horizon() != bins.front().horizon()) {
      return field + ": " + std::to_string(bins[b].horizon()) + " points per trajectory, bins[0] " +
             std::to_string(bins.front().horizon());
    }
    if (!bins[b].fixed.empty() && bins[b].fixed.horizon() != bins[b].horizon()) {
      return field + ".fixed: " + std::to_string(bins[b].fixed.horizon()) + " points per trajectory, the model " +
             std::to_string(bins[b].horizon());
    }
  }
  return "";
}

std::size_t SpeedConditionedSet::bin_index(double speed_mps) const {
  detail::check_speed(speed_mps);
  return bin_of_speed(edges_mps, static_cast<float>(speed_mps));
}

std::size_t SpeedConditionedSet::max_size() const {
  std::size_t k = 0;
  for (const DynamicSet& b : bins) k = std::max(k, b.size());
  return k;
}

TrajectorySet SpeedConditionedSet::materialise(double speed_mps) const {
  detail::throw_if_invalid("SpeedConditionedSet", validate());
  return bins[bin_index(speed_mps)].materialise(speed_mps);
}

std::vector<float> SpeedConditionedSet::materialise_padded(std::span<const float> speeds_mps, std::size_t k,
                                                           std::vector<std::size_t>* real_counts) const {
  detail::throw_if_invalid("SpeedConditionedSet", validate());
  if (k == 0) throw InputError("SpeedConditionedSet::materialise_padded: k must be >= 1");
  std::vector<std::vector<std::size_t>> members(bins.size());
  for (std::size_t i = 0; i < speeds_mps.size(); ++i) members[bin_index(speeds_mps[i])].push_back(i);
  const std::size_t stride = 2 * horizon(), per_agent = k * stride;
  std::vector<float> out(speeds_mps.size() * per_agent);
  if (real_counts) real_counts->assign(speeds_mps.size(), 0);
  for (std::size_t b = 0; b < bins.size(); ++b) {
    if (members[b].empty()) continue;
    std::vector<float> speeds(members[b].size());
    for (std::size_t i = 0; i < speeds.size(); ++i) speeds[i] = speeds_mps[members[b][i]];
    const std::vector<float> made = bins[b].materialise_many(speeds);
    const std::size_t size = bins[b].size(), real = std::min(k, size);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      const float* from = made.data() + i * size * stride;
      float* to = out.data() + members[b][i] * per_agent;
      std::copy(from, from + real * stride, to);
      for (std::size_t j = real; j < k; ++j) std::copy(from, from + stride, to + j * stride);
      if (real_counts) (*real_counts)[members[b][i]] = real;
    }
  }
  return out;
}

std::string SpeedConditionedOptions::validate() const {
  if (quantile_bins == 0) {
    if (const std::string p = check_edges(edges_mps, "edges_mps"); !p.empty()) return p;
  } else if (quantile_bins > 1000) {
    return detail::invalid_field("quantile_bins", quantile_bins, "must be at most 1000");
  }
  if (!(overlap_mps >= 0.0) || !std::isfinite(overlap_mps)) {
    return detail::invalid_field("overlap_mps", overlap_mps, "must be finite and >= 0");
  }
  if (min_candidates == 0) return detail::invalid_field("min_candidates", min_candidates, "must be >= 1");
  if (min_gain == 0) return detail::invalid_field("min_gain", min_gain, "must be >= 1");
  if (refine_iterations > 100) return detail::invalid_field("refine_iterations", refine_iterations, "must be <= 100");
  if (refine_iterations > 0 && family != BinFamily::kFixed) {
    return detail::invalid_field("refine_iterations", refine_iterations,
                                 "applies to fixed bins only (family is hybrid)");
  }
  if (min_gain > 1 && family != BinFamily::kFixed) {
    return detail::invalid_field("min_gain", min_gain, "applies to fixed bins only (family is hybrid)");
  }
  if (!(epsilon_m > 0.0) || !std::isfinite(epsilon_m)) {
    return detail::invalid_field("epsilon_m", epsilon_m, "must be finite and > 0");
  }
  HybridSetOptions h = hybrid;
  h.dynamic.epsilon_m = epsilon_m;
  if (const std::string p = h.validate(); !p.empty()) return "hybrid." + p;
  return "";
}

std::vector<double> speed_bin_edges(std::span<const float> speeds_mps, const SpeedConditionedOptions& options) {
  detail::throw_if_invalid("SpeedConditionedOptions", options.validate());
  if (speeds_mps.empty()) throw InputError("speed-conditioned set: no candidates");
  return merge_thin_bins(
      options.quantile_bins > 0 ? quantile_edges(speeds_mps, options.quantile_bins) : options.edges_mps, speeds_mps,
      std::min(options.min_candidates, speeds_mps.size()));
}

std::size_t bin_of_speed(std::span<const double> edges_mps, double speed_mps) {
  return static_cast<std::size_t>(std::upper_bound(edges_mps.begin(), edges_mps.end(), speed_mps) - edges_mps.begin());
}

SpeedRange widened_bin_range(std::span<const double> edges_mps, double overlap_mps, std::size_t bin) {
  if (bin > edges_mps.size()) {
    throw InputError("speed bins: bin " + std::to_string(bin) + " of " + std::to_string(edges_mps.size() + 1));
  }
  return {(bin == 0 ? 0.0 : edges_mps[bin - 1]) - overlap_mps,
          bin < edges_mps.size() ? edges_mps[bin] + overlap_mps : INFINITY};
}

std::vector<std::size_t> bin_members(std::span<const double> edges_mps, double overlap_mps,
                                     std::span<const float> speeds_mps, std::size_t bin) {
  const SpeedRange range = widened_bin_range(edges_mps, overlap_mps, bin);
  std::vector<std::size_t> members;
  for (std::size_t i = 0; i < speeds_mps.size(); ++i) {
    if (speeds_mps[i] >= range.lo_mps && speeds_mps[i] < range.hi_mps) members.push_back(i);
  }
  return members;
}

SpeedConditionedSet build_speed_conditioned_set(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                                const std::vector<ControlProfile>& profiles,
                                                const SpeedConditionedOptions& options) {
  detail::throw_if_invalid("SpeedConditionedOptions", options.validate());
  if (speeds_mps.size() != candidates.size()) {
    throw InputError("speeds: " + std::to_string(speeds_mps.size()) + " for " + std::to_string(candidates.size()) +
                     " candidates");
  }
  if (candidates.empty()) throw InputError("speed-conditioned set: no candidates");
  for (std::size_t i = 0; i < speeds_mps.size(); ++i) {
    const float v = speeds_mps[i];
    if (!std::isfinite(v) || v < 0.0f) {
      throw InputError("speeds: candidate " + std::to_string(i) + ": " + std::to_string(v) +
                       " m/s is not finite and >= 0");
    }
  }
  candidates.check_finite("candidates");
  const auto start = std::chrono::steady_clock::now();

  SpeedConditionedSet set;
  set.family = options.family;
  set.epsilon_m = options.epsilon_m;
  set.overlap_mps = options.overlap_mps;
  set.edges_mps = speed_bin_edges(speeds_mps, options);
  const std::size_t n_bins = set.edges_mps.size() + 1;
  for (std::size_t b = 0; b < n_bins; ++b) {
    const std::vector<std::size_t> members = bin_members(set.edges_mps, options.overlap_mps, speeds_mps, b);
    set.bins.push_back(build_bin(candidates, speeds_mps, members, profiles, options));
    if (options.show_progress) {
      const SpeedRange range = widened_bin_range(set.edges_mps, options.overlap_mps, b);
      std::cerr << "speed-conditioned set: bin " << b + 1 << "/" << n_bins << " [" << std::max(range.lo_mps, 0.0)
                << ", " << range.hi_mps
                << ") m/s: " << members.size() << " candidates -> " << set.bins.back().size() << " elements, "
                << detail::seconds_since(start) << " s\n";
    }
  }
  return set;
}

StateCoverage coverage_of_speed_conditioned_set(const SpeedConditionedSet& set, const TrajectorySet& trajectories,
                                                std::span<const float> speeds_mps,
                                                const std::vector<double>& epsilons_m, Metric metric,
                                                bool show_progress) {
  detail::throw_if_invalid("speed-conditioned set", set.validate());
  if (speeds_mps.size() != trajectories.size()) {
    throw InputError("speeds: " + std::to_string(speeds_mps.size()) + " for " + std::to_string(trajectories.size()) +
                     " trajectories");
  }
  const auto start = std::chrono::steady_clock::now();
  std::vector<std::vector<std::size_t>> members(set.bins.size());
  for (std::size_t i = 0; i < speeds_mps.size(); ++i) {
    const float v = speeds_mps[i];
    if (!std::isfinite(v) || v < 0.0f) {
      throw InputError("speeds: trajectory " + std::to_string(i) + ": " + std::to_string(v) +
                       " m/s is not finite and >= 0");
    }
    members[set.bin_index(v)].push_back(i);
  }
  StateCoverage out;
  out.nearest.distance_m.assign(trajectories.size(), 0.0);
  out.nearest.element.assign(trajectories.size(), 0);
  double element_sum = 0.0;
  for (std::size_t b = 0; b < set.bins.size(); ++b) {
    if (members[b].empty()) continue;
    std::vector<float> speeds(members[b].size());
    for (std::size_t i = 0; i < speeds.size(); ++i) speeds[i] = speeds_mps[members[b][i]];
    const StateCoverage part =
        coverage_of_dynamic_set(set.bins[b], trajectories.subset(members[b]), speeds, epsilons_m, metric, show_progress);
    for (std::size_t i = 0; i < speeds.size(); ++i) {
      out.nearest.distance_m[members[b][i]] = part.nearest.distance_m[i];
      out.nearest.element[members[b][i]] = part.nearest.element[i];
    }
    element_sum += static_cast<double>(set.bins[b].size()) * static_cast<double>(speeds.size());
    out.max_elements = std::max(out.max_elements, set.bins[b].size());
  }
  out.covered = coverage_at(out.nearest, epsilons_m);
  out.mean_elements = trajectories.empty() ? 0.0 : element_sum / static_cast<double>(trajectories.size());
  out.distance = summarise_distances(out.nearest.distance_m);
  out.seconds = detail::seconds_since(start);
  return out;
}

}  // namespace covernet::trajset
