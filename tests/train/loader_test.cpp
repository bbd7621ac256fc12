#include "covernet/train/loader.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <set>
#include <thread>

#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/synth/dataroot.hpp"
#include "../support/test_paths.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

// A raster that writes the sample's index into pixel (row 0, col 0): R = i % 256,
// G = i / 256, and 255 in the blue channel of the last pixel.
RenderFn index_render(const std::vector<data::AgentSample>& samples, int rows, int cols) {
  return [&samples, rows, cols](const data::AgentSample& s, std::span<std::uint8_t> rgb) {
    const auto it = std::find_if(samples.begin(), samples.end(),
                                 [&](const data::AgentSample& x) { return x.token() == s.token(); });
    const auto i = static_cast<std::size_t>(it - samples.begin());
    rgb[0] = static_cast<std::uint8_t>(i % 256);
    rgb[1] = static_cast<std::uint8_t>(i / 256);
    rgb[(static_cast<std::size_t>(rows) * cols - 1) * 3 + 2] = 255;
  };
}

TEST(EpochOrder, IsAPermutationThatDependsOnSeedAndEpoch) {
  const auto a = epoch_order(100, 3, 0);
  std::vector<std::size_t> sorted = a;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < 100; ++i) EXPECT_EQ(sorted[i], i);
  EXPECT_EQ(a, epoch_order(100, 3, 0));  // recomputed on resume: must be a function of (seed, epoch)
  EXPECT_NE(a, epoch_order(100, 3, 1));
  EXPECT_NE(a, epoch_order(100, 4, 0));
  EXPECT_TRUE(epoch_order(0, 3, 0).empty());
  EXPECT_EQ(epoch_order(1, 3, 0), std::vector<std::size_t>{0});
}

TEST(EpochBatches, RankSlicesTileTheGlobalBatch) {
  // 10 samples, batch 4, drop_last: two global batches of the epoch's order.
  const auto order = epoch_order(10, 5, 2);
  const auto global = epoch_batches(10, 4, 5, 2, {.shuffle = true, .drop_last = true});
  ASSERT_EQ(global.size(), 2u);
  EXPECT_EQ(global[0], std::vector<std::size_t>(order.begin(), order.begin() + 4));
  EXPECT_EQ(global[1], std::vector<std::size_t>(order.begin() + 4, order.begin() + 8));
  const auto r0 = epoch_batches(10, 4, 5, 2, {.shuffle = true, .drop_last = true, .rank = 0, .world_size = 2});
  const auto r1 = epoch_batches(10, 4, 5, 2, {.shuffle = true, .drop_last = true, .rank = 1, .world_size = 2});
  ASSERT_EQ(r0.size(), 2u);
  ASSERT_EQ(r1.size(), 2u);
  for (int b = 0; b < 2; ++b) {
    EXPECT_EQ(r0[b], std::vector<std::size_t>(global[b].begin(), global[b].begin() + 2));
    EXPECT_EQ(r1[b], std::vector<std::size_t>(global[b].begin() + 2, global[b].end()));
  }
  // Without drop_last the partial batch stays; without shuffle the order is 0..n-1.
  const auto plain = epoch_batches(10, 4, 5, 2, {.shuffle = false, .drop_last = false});
  ASSERT_EQ(plain.size(), 3u);
  EXPECT_EQ(plain[2], (std::vector<std::size_t>{8, 9}));
  EXPECT_THROW((epoch_batches(10, 3, 5, 0, {.shuffle = true, .drop_last = true, .rank = 0, .world_size = 2})),
               std::invalid_argument);
}

TEST(ModelState, FollowsTheNanPolicy) {
  data::AgentSample s;
  s.speed_mps = 3.5;
  s.heading_change_rate_radps = -0.25;  // acceleration unknown (the devkit's NaN)
  const auto state = model_state(s);
  EXPECT_EQ(state[0], 3.5f);
  EXPECT_EQ(state[1], 0.0f);
  EXPECT_EQ(state[2], -0.25f);
  EXPECT_EQ(state[3], 1.0f);
  EXPECT_EQ(state[4], 0.0f);
  EXPECT_EQ(state[5], 1.0f);
}

TEST(RgbToChw, SplitsChannelsAndScalesTo01) {
  // 1 x 2 image: pixel 0 = (255, 0, 51), pixel 1 = (0, 102, 255).
  const std::vector<std::uint8_t> rgb = {255, 0, 51, 0, 102, 255};
  std::vector<float> chw(6);
  rgb_to_chw(rgb, 1, 2, chw.data());
  const std::vector<float> expected = {1.0f, 0.0f, 0.0f, 0.4f, 0.2f, 1.0f};
  for (int i = 0; i < 6; ++i) EXPECT_FLOAT_EQ(chw[i], expected[i]) << i;
}

TEST(BatchLoader, BuildsBatchesInJobOrderWhateverTheThreadCount) {
  const auto samples = testing::synthetic_samples(20, 1);
  const int rows = 4, cols = 5, horizon = 12;
  const auto jobs = epoch_batches(samples.size(), 3, 9, 0, {.shuffle = true, .drop_last = false});
  std::vector<std::vector<float>> first_images;
  for (int threads : {1, 3}) {
    LoaderOptions o;
    o.rows = rows;
    o.cols = cols;
    o.horizon_points = horizon;
    o.threads = threads;
    o.prefetch_batches = 2;
    BatchLoader loader(samples, index_render(samples, rows, cols), jobs, o);
    std::size_t count = 0;
    while (auto b = loader.next()) {
      ASSERT_EQ(b->index, count);
      ASSERT_EQ(b->samples, jobs[count]);
      const std::size_t plane = rows * cols;
      ASSERT_EQ(b->images.size(), b->samples.size() * 3 * plane);
      for (std::size_t j = 0; j < b->samples.size(); ++j) {
        const std::size_t i = b->samples[j];
        const float* img = b->images.data() + j * 3 * plane;
        EXPECT_FLOAT_EQ(img[0], static_cast<float>(i % 256) / 255.0f);  // R plane, pixel 0
        EXPECT_FLOAT_EQ(img[plane], static_cast<float>(i / 256) / 255.0f);  // G plane, pixel 0
        EXPECT_FLOAT_EQ(img[3 * plane - 1], 1.0f);                       // B plane, last pixel
        EXPECT_FLOAT_EQ(img[1], 0.0f);  // the buffer is cleared between samples
        const auto state = model_state(samples[i]);
        for (int k = 0; k < kStateSize; ++k) EXPECT_EQ(b->state[j * kStateSize + k], state[k]);
        for (int t = 0; t < horizon; ++t) {
          EXPECT_EQ(b->future[(j * horizon + t) * 2], static_cast<float>(samples[i].future_agent[t].x));
          EXPECT_EQ(b->future[(j * horizon + t) * 2 + 1], static_cast<float>(samples[i].future_agent[t].y));
        }
      }
      if (count == 0) first_images.push_back(b->images);
      ++count;
    }
    EXPECT_EQ(count, jobs.size());
    const LoaderStats stats = loader.stats();
    EXPECT_EQ(stats.batches, jobs.size());
    EXPECT_EQ(stats.samples, samples.size());
  }
  EXPECT_EQ(first_images[0], first_images[1]);
}

TEST(BatchLoader, PrefetchIsBounded) {
  const auto samples = testing::synthetic_samples(40, 2);
  std::atomic<int> rendered{0};
  RenderFn render = [&](const data::AgentSample&, std::span<std::uint8_t>) { ++rendered; };
  const auto jobs = epoch_batches(samples.size(), 2, 1, 0, {.shuffle = false, .drop_last = true});  // 20 batches of 2
  LoaderOptions o;
  o.rows = 2;
  o.cols = 2;
  o.threads = 4;
  o.prefetch_batches = 3;
  BatchLoader loader(samples, render, jobs, o);
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  // Nothing consumed: at most prefetch_batches batches of 2 samples started.
  EXPECT_EQ(rendered.load(), 6);
  ASSERT_TRUE(loader.next().has_value());
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  EXPECT_EQ(rendered.load(), 8);
}

TEST(BatchLoader, RethrowsAWorkersError) {
  auto samples = testing::synthetic_samples(6, 3);
  samples[4].future_agent[7].x = std::numeric_limits<double>::quiet_NaN();
  LoaderOptions o;
  o.rows = 2;
  o.cols = 2;
  o.threads = 2;
  BatchLoader loader(samples, [](const data::AgentSample&, std::span<std::uint8_t>) {},
                     epoch_batches(6, 2, 0, 0, {.shuffle = false, .drop_last = true}), o);
  try {
    while (loader.next()) {
    }
    FAIL() << "expected an InputError for the NaN future";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(samples[4].token()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not finite"), std::string::npos) << e.what();
  }
}

TEST(LoadSplitSamples, KeepsSamplesWithAFullFutureInSplitOrder) {
  const auto dir = covernet::testing::temp_dir("train_split");
  synth::SynthOptions o;
  o.out = dir;
  o.scenes = 2;
  o.maps = 1;
  o.val_fraction = 0.5;
  o.traffic.scene_seconds = 10.0;
  o.traffic.vehicles = 4;
  o.traffic.pedestrians = 0;
  o.write_map_masks = false;
  o.show_progress = false;
  synth::generate_dataroot(o);
  const auto tables = data::nuscenes::Tables::load(dir, o.version);
  const auto split = data::nuscenes::load_prediction_split(dir, "train");
  ASSERT_FALSE(split.tokens.empty());
  const SplitSamples got = load_split_samples(tables, "train", 12, 0);
  EXPECT_EQ(got.tokens, split.tokens.size());
  EXPECT_EQ(got.samples.size() + got.short_future, split.tokens.size());
  const data::nuscenes::PredictHelper helper(tables);
  std::size_t k = 0;
  for (const auto& token : split.tokens) {
    const auto s = helper.agent_sample(token);
    if (s.future_agent.size() < 12) continue;
    ASSERT_LT(k, got.samples.size());
    EXPECT_EQ(got.samples[k].token(), token);
    ASSERT_EQ(got.samples[k].future_agent.size(), 12u);
    EXPECT_EQ(got.samples[k].future_agent[11], s.future_agent[11]);
    EXPECT_EQ(got.samples[k].future_global[11], s.future_global[11]);
    ++k;
  }
  EXPECT_EQ(k, got.samples.size());
  // A cap spreads evenly over the split (sample floor(i * k / max)), not its first samples.
  ASSERT_GE(k, 6u);
  const SplitSamples capped = load_split_samples(tables, "train", 12, 3);
  ASSERT_EQ(capped.samples.size(), 3u);
  EXPECT_EQ(capped.tokens, split.tokens.size());
  EXPECT_EQ(capped.short_future, got.short_future);
  for (std::size_t i = 0; i < 3; ++i) EXPECT_EQ(capped.samples[i].token(), got.samples[i * k / 3].token()) << i;
  EXPECT_NE(capped.samples[2].token(), got.samples[2].token());  // not the prefix
  EXPECT_EQ(load_split_samples(tables, "train", 12, k + 5).samples.size(), k);
  EXPECT_THROW(load_split_samples(tables, "no_such_split", 12, 0), InputError);
}

}  // namespace
}  // namespace covernet::train
