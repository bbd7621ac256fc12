#pragma once
// State-conditioned trajectory sets (beyond the paper, issue 17): the set an agent gets
// depends on its present speed through more than the profiles of a dynamic set. The
// speed axis is cut into bins; each bin holds its own set — a fixed greedy cover, or a
// hybrid (hybrid_set.hpp) — built from the candidates whose speed lies in the bin
// widened by `overlap_mps` on each side, so that a future just across a bin edge is
// still covered by the bin an agent near that edge gets. An agent at speed v gets the
// set of the one bin whose range [lo, hi) holds v: a few hundred elements of the speed
// it drives at instead of the few thousand one cover of every speed needs.
//
// Why speed: it decides most of a 6 s future's extent (a car at 2 m/s and one at 15 m/s
// share almost no futures), and it is known at prediction time. Acceleration and yaw
// rate are noisier (NaN on first annotations) and left to the set's profiles.
//
// Materialisation: bin(v)'s DynamicSet at v (dynamic_set.hpp's rule; a fixed bin is a
// DynamicSet with no profiles). Models need one K for every agent: materialise_padded
// gives the first min(K, |bin|) elements, then copies of element 0 up to K, and says how
// many are real (a model masks the copies out of its softmax: model_inputs.hpp).
//
// A plain dynamic or hybrid set is the one-bin case (from_dynamic_set), so one reader
// (speed_set_file.hpp) and one coverage call serve every speed-dependent set.

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "covernet/trajset/coverage.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/hybrid_set.hpp"

namespace covernet::trajset {

enum class BinFamily { kFixed, kHybrid };
std::optional<BinFamily> parse_bin_family(std::string_view text);  // "fixed" | "hybrid"
std::string_view bin_family_name(BinFamily family);

struct SpeedConditionedSet {
  // Interior bin edges, m/s, strictly increasing and > 0: bin 0 is [0, e0), bin i is
  // [e(i-1), e(i)), the last is [e(last), +inf). bins.size() == edges_mps.size() + 1.
  std::vector<double> edges_mps;
  std::vector<DynamicSet> bins;  // every bin non-empty, one horizon and model
  BinFamily family = BinFamily::kFixed;
  double epsilon_m = 0.0;    // the tolerance each bin was built for (informational)
  double overlap_mps = 0.0;  // how far each bin's candidates reached beyond it (informational)

  // A one-bin set holding `set` (a plain dynamic or hybrid set).
  static SpeedConditionedSet from_dynamic_set(DynamicSet set);

  // Empty when usable; else what is wrong ("bins[3]: holds no elements", ...).
  std::string validate() const;

  // The bin holding `speed_mps` (taken as float32, as materialise): InputError for a
  // negative or non-finite speed.
  std::size_t bin_index(double speed_mps) const;
  std::size_t size_at(double speed_mps) const { return bins[bin_index(speed_mps)].size(); }
  std::size_t max_size() const;   // the largest bin
  std::size_t horizon() const { return bins.empty() ? 0 : bins.front().horizon(); }

  // [|bin|, T, 2]: bin(v)'s set at v.
  TrajectorySet materialise(double speed_mps) const;

  // [B, k, T, 2] float32, C order, for `k` >= 1: slice b holds the first min(k, |bin|)
  // elements of bin(speeds[b])'s set at speeds[b] (bit for bit as materialise), then
  // copies of its element 0. `real_counts`, when given, receives min(k, |bin|) per agent.
  // Agents are grouped by bin and each group goes through DynamicSet::materialise_many.
  std::vector<float> materialise_padded(std::span<const float> speeds_mps, std::size_t k,
                                        std::vector<std::size_t>* real_counts = nullptr) const;
};

struct SpeedConditionedOptions {
  // Interior edges, m/s, strictly increasing, > 0 (layout above). Default: 1 m/s bins to
  // 16 m/s, 2 m/s bins to 20, then one bin for everything faster.
  std::vector<double> edges_mps{1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 18, 20};
  // > 0: instead of edges_mps, this many bins with edges at the candidates' speed
  // quantiles (equal counts; edges that would repeat are dropped).
  std::size_t quantile_bins = 0;
  double overlap_mps = 0.5;  // >= 0: each bin's candidates reach this far beyond it
  // Bins whose own range holds fewer candidates than this are merged (sweeping up from
  // 0 m/s, a thin bin joins the next faster one; a thin top bin joins the one below), so
  // that no bin is built from a handful of futures and every agent gets a set learnt
  // from enough of its kind. >= 1.
  std::size_t min_candidates = 100;
  BinFamily family = BinFamily::kFixed;
  // epsilon_m, model and progress for every bin; for kHybrid also the hybrid's order and
  // never_larger (hybrid.dynamic.epsilon_m is replaced by epsilon_m).
  double epsilon_m = 2.0;
  // kFixed: each bin's greedy stops when a pick would cover fewer new candidates
  // (fixed_cover.hpp's min_gain; 1: every candidate covered).
  std::size_t min_gain = 1;
  // kFixed: after each bin's greedy, this many refine_to_means iterations on the bin's
  // candidates (refine_to_means.hpp: elements move to the mean of what they cover; the
  // bins then no longer cover every candidate). 0: the greedy covers as they are. <= 100.
  std::size_t refine_iterations = 0;
  HybridSetOptions hybrid;
  bool show_progress = true;

  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

// The interior edges build_speed_conditioned_set gives candidates at these speeds:
// options.edges_mps or the speeds' quantiles, thin bins merged. Speeds as that checks them.
std::vector<double> speed_bin_edges(std::span<const float> speeds_mps, const SpeedConditionedOptions& options);

// The bin holding `speed_mps` among these interior edges: the number of edges <= it (an
// edge belongs to the bin above it). No checks: SpeedConditionedSet::bin_index checks the
// speed and rounds it to float32 first, as every reader of a set does.
std::size_t bin_of_speed(std::span<const double> edges_mps, double speed_mps);

// The speeds bin `bin` of a set with these edges is built from: its range widened by
// overlap_mps on each side, [lo - overlap, hi + overlap), m/s (lo may be negative; the
// last bin's hi is +inf). InputError for a bin past the last.
struct SpeedRange {
  double lo_mps = 0.0, hi_mps = 0.0;
};
SpeedRange widened_bin_range(std::span<const double> edges_mps, double overlap_mps, std::size_t bin);
// The candidates bin `bin` is built from, ascending: those whose speed lies in
// widened_bin_range.
std::vector<std::size_t> bin_members(std::span<const double> edges_mps, double overlap_mps,
                                     std::span<const float> speeds_mps, std::size_t bin);

// Throws InputError for invalid options, a speed count that is not one per candidate,
// negative or non-finite speeds, non-finite candidates, and no candidates.
SpeedConditionedSet build_speed_conditioned_set(const TrajectorySet& candidates, std::span<const float> speeds_mps,
                                                const std::vector<ControlProfile>& profiles,
                                                const SpeedConditionedOptions& options);

// Coverage of trajectories, each against the set of its own speed's bin at that speed
// (coverage_of_dynamic_set per bin). nearest.element indexes the bin's materialised set;
// mean_elements and max_elements are over the trajectories' own bins. Throws as
// coverage_of_dynamic_set, and InputError for an invalid set.
StateCoverage coverage_of_speed_conditioned_set(const SpeedConditionedSet& set, const TrajectorySet& trajectories,
                                                std::span<const float> speeds_mps,
                                                const std::vector<double>& epsilons_m,
                                                Metric metric = Metric::kMax, bool show_progress = true);

}  // namespace covernet::trajset
