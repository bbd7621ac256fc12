#include "covernet/trajset/speed_conditioned_set.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/trajset/refine_to_means.hpp"
#include "covernet/trajset/set_file.hpp"
#include "dynamic_test_sets.hpp"

namespace covernet::trajset {
namespace {

namespace fs = std::filesystem;

constexpr std::size_t kT = 12;

// A straight line along +y ending at `reach` metres, x offset `x`.
std::vector<float> line(float x, float reach) {
  std::vector<float> xy(2 * kT);
  for (std::size_t t = 0; t < kT; ++t) {
    xy[2 * t] = x;
    xy[2 * t + 1] = reach * static_cast<float>(t + 1) / static_cast<float>(kT);
  }
  return xy;
}

DynamicSet fixed_bin(std::initializer_list<float> reaches) {
  DynamicSet set;
  set.hybrid = true;
  std::vector<float> xy;
  for (float r : reaches) {
    const std::vector<float> one = line(0.0f, r);
    xy.insert(xy.end(), one.begin(), one.end());
  }
  set.fixed = TrajectorySet(reaches.size(), kT, xy);
  return set;
}

// Three bins: [0, 1) -> {3, 5}, [1, 4) -> {10}, [4, inf) -> {30, 40, 50}.
SpeedConditionedSet three_bins() {
  SpeedConditionedSet set;
  set.edges_mps = {1.0, 4.0};
  set.bins = {fixed_bin({3, 5}), fixed_bin({10}), fixed_bin({30, 40, 50})};
  set.epsilon_m = 2.0;
  return set;
}

TEST(SpeedConditionedSet, AnAgentGetsTheBinOfItsSpeedWithEdgesInTheUpperBin) {
  const SpeedConditionedSet set = three_bins();
  ASSERT_EQ(set.validate(), "");
  EXPECT_EQ(set.bin_index(0.0), 0u);
  EXPECT_EQ(set.bin_index(0.999), 0u);
  EXPECT_EQ(set.bin_index(1.0), 1u);  // [1, 4)
  EXPECT_EQ(set.bin_index(3.9), 1u);
  EXPECT_EQ(set.bin_index(4.0), 2u);
  EXPECT_EQ(set.bin_index(1e6), 2u);
  EXPECT_EQ(set.size_at(2.0), 1u);
  EXPECT_EQ(set.max_size(), 3u);
  EXPECT_EQ(set.materialise(2.0).values(), line(0.0f, 10.0f));
  EXPECT_EQ(set.materialise(7.0).size(), 3u);
  EXPECT_THROW(set.bin_index(-0.5), InputError);
  EXPECT_THROW(set.bin_index(std::nan("")), InputError);
  // The rule itself, as the builder and the candidate ceiling use it.
  const std::vector<double> edges{1.0, 4.0};
  EXPECT_EQ(bin_of_speed(edges, 0.5), 0u);
  EXPECT_EQ(bin_of_speed(edges, 1.0), 1u);
  EXPECT_EQ(bin_of_speed(edges, 3.999), 1u);
  EXPECT_EQ(bin_of_speed(edges, 4.0), 2u);
  EXPECT_EQ(bin_of_speed({}, 7.0), 0u) << "one bin";
}

TEST(SpeedConditionedSet, PaddedMaterialisationRepeatsElementZeroAndCountsTheRealOnes) {
  const SpeedConditionedSet set = three_bins();
  const std::vector<float> speeds{0.5f, 2.0f, 9.0f};
  std::vector<std::size_t> real;
  const std::vector<float> out = set.materialise_padded(speeds, 2, &real);
  ASSERT_EQ(out.size(), 3 * 2 * 2 * kT);
  EXPECT_EQ(real, (std::vector<std::size_t>{2, 1, 2}));  // bin 2's third element is cut
  auto slot = [&](std::size_t b, std::size_t k) {
    return std::vector<float>(out.begin() + static_cast<std::ptrdiff_t>((b * 2 + k) * 2 * kT),
                              out.begin() + static_cast<std::ptrdiff_t>((b * 2 + k + 1) * 2 * kT));
  };
  EXPECT_EQ(slot(0, 1), line(0.0f, 5.0f));
  EXPECT_EQ(slot(1, 0), line(0.0f, 10.0f));
  EXPECT_EQ(slot(1, 1), line(0.0f, 10.0f));  // the copy of element 0
  EXPECT_EQ(slot(2, 1), line(0.0f, 40.0f));
  EXPECT_THROW(set.materialise_padded(speeds, 0), InputError);
}

TEST(SpeedConditionedSet, ValidateNamesTheBinAtFault) {
  SpeedConditionedSet set = three_bins();
  set.bins[1] = DynamicSet{};
  set.bins[1].hybrid = true;
  EXPECT_EQ(set.validate(), "bins[1]: holds no elements");
  set = three_bins();
  set.edges_mps = {4.0, 1.0};
  EXPECT_NE(set.validate().find("strictly increasing"), std::string::npos);
  set = three_bins();
  set.bins.pop_back();
  EXPECT_NE(set.validate().find("one more set than edges"), std::string::npos);
}

TEST(SpeedConditionedSet, EachBinIsBuiltFromItsRangeWidenedByTheOverlap) {
  // Edges 2 and 5, overlap 0.5: bin 0 from [-0.5, 2.5), bin 1 from [1.5, 5.5), bin 2 from
  // [4.5, inf). A speed at a widened edge belongs to the bin whose range starts there.
  const std::vector<double> edges{2.0, 5.0};
  EXPECT_EQ(widened_bin_range(edges, 0.5, 0).lo_mps, -0.5);
  EXPECT_EQ(widened_bin_range(edges, 0.5, 0).hi_mps, 2.5);
  EXPECT_EQ(widened_bin_range(edges, 0.5, 1).lo_mps, 1.5);
  EXPECT_EQ(widened_bin_range(edges, 0.5, 1).hi_mps, 5.5);
  EXPECT_EQ(widened_bin_range(edges, 0.5, 2).hi_mps, INFINITY);
  const std::vector<float> speeds{0.0f, 1.5f, 2.5f, 4.5f, 5.5f, 30.0f};
  EXPECT_EQ(bin_members(edges, 0.5, speeds, 0), (std::vector<std::size_t>{0, 1}));
  EXPECT_EQ(bin_members(edges, 0.5, speeds, 1), (std::vector<std::size_t>{1, 2, 3}));
  EXPECT_EQ(bin_members(edges, 0.5, speeds, 2), (std::vector<std::size_t>{3, 4, 5}));
  EXPECT_EQ(bin_members(edges, 0.0, speeds, 1), (std::vector<std::size_t>{2, 3}));
  EXPECT_THROW(widened_bin_range(edges, 0.5, 3), InputError);
}

TEST(SpeedConditionedSet, ThinBinsJoinTheNextFasterOne) {
  // Five candidates below 1 m/s, one in [1, 2), five at 2.5 m/s: with at least two per
  // bin, [1, 2) joins [2, inf) and the edge at 2 goes.
  std::vector<float> xy, speeds;
  for (int i = 0; i < 11; ++i) {
    const float v = i < 5 ? 0.5f : (i == 5 ? 1.5f : 2.5f);
    const std::vector<float> one = line(0.0f, 6.0f * v + 0.01f * static_cast<float>(i));
    xy.insert(xy.end(), one.begin(), one.end());
    speeds.push_back(v);
  }
  const TrajectorySet candidates(11, kT, xy);
  SpeedConditionedOptions options;
  options.edges_mps = {1.0, 2.0};
  options.min_candidates = 2;
  options.overlap_mps = 0.0;
  options.show_progress = false;
  const SpeedConditionedSet set = build_speed_conditioned_set(candidates, speeds, {}, options);
  EXPECT_EQ(set.edges_mps, std::vector<double>{1.0});
  ASSERT_EQ(set.bins.size(), 2u);
  EXPECT_EQ(set.bins[1].size(), 2u);  // reaches 9 m (1.5 m/s) and 15 m (2.5 m/s): no shared element
  // Six: [0, 1) is thin and joins [1, 2) (six together); [2, inf) is a thin remainder
  // and joins them: one bin.
  options.min_candidates = 6;
  EXPECT_TRUE(build_speed_conditioned_set(candidates, speeds, {}, options).edges_mps.empty());
  // A thin run in the middle does not all fall into one bin: 10 at 0.5, then 3 each at
  // 1.5, 2.5, 3.5, 4.5 m/s with edges 1..4 and at least 5: [0,1), [1,3), [3,inf).
  std::vector<float> xy2, speeds2;
  for (int i = 0; i < 22; ++i) {
    const float v = i < 10 ? 0.5f : 1.5f + static_cast<float>((i - 10) / 3);
    const std::vector<float> one = line(0.0f, 6.0f * v);
    xy2.insert(xy2.end(), one.begin(), one.end());
    speeds2.push_back(v);
  }
  options.edges_mps = {1.0, 2.0, 3.0, 4.0};
  options.min_candidates = 5;
  EXPECT_EQ(build_speed_conditioned_set(TrajectorySet(22, kT, xy2), speeds2, {}, options).edges_mps,
            (std::vector<double>{1.0, 3.0}));
}

TEST(SpeedConditionedSet, OverlapLetsABinCoverFuturesJustAcrossItsEdge) {
  // Bin [0, 1) built without overlap knows only its own futures (reach 3 m); with 0.5 m/s
  // of overlap it also learns the future of the agent at 1.2 m/s (reach 12 m).
  const std::vector<float> a = line(0.0f, 3.0f), b = line(0.0f, 12.0f);
  std::vector<float> xy = a;
  xy.insert(xy.end(), b.begin(), b.end());
  const TrajectorySet candidates(2, kT, xy);
  const std::vector<float> speeds{0.4f, 1.2f};
  SpeedConditionedOptions options;
  options.edges_mps = {1.0};
  options.min_candidates = 1;
  options.show_progress = false;
  options.overlap_mps = 0.0;
  EXPECT_EQ(build_speed_conditioned_set(candidates, speeds, {}, options).bins[0].size(), 1u);
  options.overlap_mps = 0.5;
  const SpeedConditionedSet wide = build_speed_conditioned_set(candidates, speeds, {}, options);
  EXPECT_EQ(wide.bins[0].size(), 2u);  // [0, 1.5) holds both
  EXPECT_EQ(wide.bins[1].size(), 1u);  // [0.5, inf) holds only the 1.2 m/s one
}

TEST(SpeedConditionedSet, EveryBinCoversItsOwnCandidatesFixedAndHybrid) {
  const testing::SampledWithSpeeds s = testing::sampled_with_speeds(600, 3);
  const std::vector<ControlProfile> grid = testing::small_grid();
  for (BinFamily family : {BinFamily::kFixed, BinFamily::kHybrid}) {
    SpeedConditionedOptions options;
    options.family = family;
    options.epsilon_m = 2.0;
    options.edges_mps = {3.0, 6.0, 10.0};
    options.min_candidates = 20;
    options.show_progress = false;
    const SpeedConditionedSet set = build_speed_conditioned_set(s.futures, s.speeds, grid, options);
    ASSERT_EQ(set.validate(), "");
    const StateCoverage c = coverage_of_speed_conditioned_set(set, s.futures, s.speeds, {2.0}, Metric::kMax, false);
    EXPECT_EQ(c.covered[0], 1.0) << bin_family_name(family);
    // Elements per agent: the mean of the sizes of each candidate's own bin.
    double sum = 0.0;
    std::size_t largest = 0;
    for (float v : s.speeds) {
      sum += static_cast<double>(set.size_at(v));
      largest = std::max(largest, set.size_at(v));
    }
    EXPECT_DOUBLE_EQ(c.mean_elements, sum / static_cast<double>(s.speeds.size()));
    EXPECT_EQ(c.max_elements, largest);
    // Each nearest distance is the one against the bin's own materialised set.
    for (std::size_t i = 0; i < s.futures.size(); i += 97) {
      const TrajectorySet own = set.materialise(s.speeds[i]);
      const Nearest n = nearest_elements(own, s.futures.subset(std::vector<std::size_t>{i}), Metric::kMax, false);
      EXPECT_EQ(c.nearest.distance_m[i], n.distance_m[0]);
      EXPECT_EQ(c.nearest.element[i], n.element[0]);
    }
  }
}

TEST(SpeedConditionedSet, RefinedFixedBinsAreEachBinsGreedyCoverMovedToTheMeansOfItsOwnCandidates) {
  const testing::SampledWithSpeeds s = testing::sampled_with_speeds(600, 5);
  SpeedConditionedOptions options;
  options.epsilon_m = 2.0;
  options.edges_mps = {3.0, 6.0, 10.0};
  options.overlap_mps = 0.5;
  options.min_candidates = 20;
  options.show_progress = false;
  const SpeedConditionedSet plain = build_speed_conditioned_set(s.futures, s.speeds, {}, options);
  options.refine_iterations = 2;
  const SpeedConditionedSet refined = build_speed_conditioned_set(s.futures, s.speeds, {}, options);
  ASSERT_EQ(refined.edges_mps, plain.edges_mps);
  ASSERT_EQ(refined.bins.size(), plain.bins.size());
  std::vector<double> lo = {0.0}, hi = refined.edges_mps;  // the bins after any merging
  lo.insert(lo.end(), refined.edges_mps.begin(), refined.edges_mps.end());
  hi.push_back(1e9);
  std::size_t moved = 0;
  for (std::size_t b = 0; b < plain.bins.size(); ++b) {
    // The bin's own candidates: speeds in [lo - overlap, hi + overlap).
    std::vector<std::size_t> members;
    for (std::size_t i = 0; i < s.speeds.size(); ++i) {
      if (s.speeds[i] >= lo[b] - 0.5 && s.speeds[i] < hi[b] + 0.5) members.push_back(i);
    }
    const TrajectorySet expected = refine_to_means(plain.bins[b].fixed, s.futures.subset(members), 2.0, 2);
    EXPECT_EQ(refined.bins[b].fixed.values(), expected.values()) << "bin " << b;
    if (refined.bins[b].fixed.values() != plain.bins[b].fixed.values()) ++moved;
  }
  EXPECT_GT(moved, 0u) << "refinement moved no bin's elements";
}

TEST(SpeedConditionedSet, QuantileBinsSplitTheCandidatesEvenly) {
  // Speeds 0, 1, ..., 99: quartiles (numpy linear) at 24.75, 49.5, 74.25.
  std::vector<float> xy, speeds;
  for (int i = 0; i < 100; ++i) {
    const std::vector<float> one = line(0.0f, static_cast<float>(i));
    xy.insert(xy.end(), one.begin(), one.end());
    speeds.push_back(static_cast<float>(i));
  }
  SpeedConditionedOptions options;
  options.quantile_bins = 4;
  options.min_candidates = 1;
  options.show_progress = false;
  const SpeedConditionedSet set = build_speed_conditioned_set(TrajectorySet(100, kT, xy), speeds, {}, options);
  EXPECT_EQ(set.edges_mps, (std::vector<double>{24.75, 49.5, 74.25}));
}

TEST(SpeedConditionedSet, OptionsAndInputsAreChecked) {
  SpeedConditionedOptions options;
  options.edges_mps = {2.0, 2.0};
  EXPECT_NE(options.validate().find("strictly increasing"), std::string::npos);
  options.edges_mps = {0.0};
  EXPECT_NE(options.validate().find("> 0"), std::string::npos);
  options.edges_mps = {1.0};
  options.overlap_mps = -1.0;
  EXPECT_NE(options.validate().find("overlap_mps"), std::string::npos);
  options.overlap_mps = 0.5;
  options.min_candidates = 0;
  EXPECT_NE(options.validate().find("min_candidates"), std::string::npos);
  options.min_candidates = 1;
  options.refine_iterations = 101;
  EXPECT_NE(options.validate().find("refine_iterations = 101: must be <= 100"), std::string::npos);
  options.refine_iterations = 1;
  options.family = BinFamily::kHybrid;
  EXPECT_NE(options.validate().find("refine_iterations = 1: applies to fixed bins only"), std::string::npos);
  options.family = BinFamily::kFixed;
  EXPECT_EQ(options.validate(), "");
  const TrajectorySet one(1, kT, line(0.0f, 5.0f));
  EXPECT_THROW(build_speed_conditioned_set(one, std::vector<float>{1.0f, 2.0f}, {}, options), InputError);
  EXPECT_THROW(build_speed_conditioned_set(one, std::vector<float>{-1.0f}, {}, options), InputError);
}

TEST(SpeedConditionedSetFile, RoundTripsAndReadsADynamicSetAsOneBin) {
  const fs::path dir = covernet::testing::temp_dir("speed_set_file");
  SpeedConditionedSet set = three_bins();
  set.overlap_mps = 0.5;
  set.bins[2].profiles = {ControlProfile::constant(0.5, -1.0, 6.0)};
  set.family = BinFamily::kHybrid;
  write_speed_conditioned_set(dir / "s.json", set);
  const SpeedConditionedSet back = read_speed_conditioned_set(dir / "s.json");
  EXPECT_EQ(back.edges_mps, set.edges_mps);
  EXPECT_EQ(back.family, BinFamily::kHybrid);
  EXPECT_EQ(back.overlap_mps, 0.5);
  ASSERT_EQ(back.bins.size(), 3u);
  for (float v : {0.2f, 2.5f, 11.0f}) EXPECT_EQ(back.materialise(v).values(), set.materialise(v).values());

  write_dynamic_set(dir / "d.json", set.bins[2]);
  const SpeedConditionedSet single = read_speed_conditioned_set(dir / "d.json");
  EXPECT_TRUE(single.edges_mps.empty());
  ASSERT_EQ(single.bins.size(), 1u);
  EXPECT_EQ(single.materialise(11.0).values(), set.bins[2].materialise(11.0).values());
}

TEST(SpeedConditionedSetFile, ErrorsNameTheFieldInsideTheBin) {
  const fs::path dir = covernet::testing::temp_dir("speed_set_file_errors");
  write_speed_conditioned_set(dir / "s.json", three_bins());
  std::ifstream in(dir / "s.json");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auto message_of = [&](const std::string& changed) {
    io::write_text_atomic(dir / "bad.json", changed);
    try {
      read_speed_conditioned_set(dir / "bad.json");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string bad = text;
  bad.replace(bad.rfind("\"kind\":\"hybrid\""), 15, "\"kind\":\"other\"");
  EXPECT_NE(message_of(bad).find("bad.json: bins[2].kind: 'other' is not dynamic or hybrid"), std::string::npos)
      << message_of(bad);
  bad = text;
  bad.replace(bad.find("\"edges_mps\":[1.0,4.0]"), 21, "\"edges_mps\":[1.0]");
  EXPECT_NE(message_of(bad).find("one more set than edges"), std::string::npos) << message_of(bad);
  bad = text;
  bad.replace(bad.find("\"family\":\"fixed\""), 16, "\"family\":\"mixed\"");
  EXPECT_NE(message_of(bad).find("family: 'mixed' is not fixed or hybrid"), std::string::npos);
}

}  // namespace
}  // namespace covernet::trajset
