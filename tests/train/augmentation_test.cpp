// The training augmentation (train/augmentation.hpp) and its use by the training loader:
// the draw, the frame honesty of the warp (a marker drawn at a future point's pixel is
// found at the transformed future point's pixel), the identity, determinism whatever the
// thread count or batch split, the dropout rates, and that only the fitted split is
// augmented (train_on's validation renders the selection split untouched).

#include "covernet/train/augmentation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <numbers>
#include <set>

#include "covernet/core/random.hpp"
#include "covernet/synth/dataroot.hpp"
#include "covernet/train/loader.hpp"
#include "covernet/train/trainer.hpp"
#include "../support/test_paths.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

using geometry::Vec2;

constexpr double kDeg = std::numbers::pi / 180.0;

// A raster that is not square and whose agent is off-centre, so that a swapped row and
// column (or a wrong sign) cannot pass: 60 x 40 px at 0.5 m/px, 22 m ahead, 8 m behind,
// 8 m left, 12 m right: the agent at row 44, col 16.
raster::RasterOptions odd_raster() {
  raster::RasterOptions o;
  o.resolution_m_per_px = 0.5;
  o.ahead_m = 22;
  o.behind_m = 8;
  o.left_m = 8;
  o.right_m = 12;
  return o;
}

TEST(RasterGeometry, PutsTheAgentWhereTheRasterizerDoes) {
  const RasterGeometry g = raster_geometry(raster::RasterOptions{});
  EXPECT_EQ(g.rows, 500);
  EXPECT_EQ(g.cols, 500);
  EXPECT_DOUBLE_EQ(g.agent_row, 400.0);  // paper §3.1: the agent at row 400, column 250
  EXPECT_DOUBLE_EQ(g.agent_col, 250.0);
  EXPECT_EQ(g.pixel_of({0, 0}), (Vec2{250, 400}));
  EXPECT_EQ(g.pixel_of({1, 2}), (Vec2{260, 380}));  // 1 m right, 2 m ahead (up)
  const RasterGeometry o = raster_geometry(odd_raster());
  EXPECT_EQ(o.rows, 60);
  EXPECT_EQ(o.cols, 40);
  EXPECT_EQ(o.pixel_of({0, 0}), (Vec2{16, 44}));
  EXPECT_EQ(o.pixel_of({-2, -1}), (Vec2{12, 46}));
}

TEST(SampleAugmentation, IsARotationAboutTheAgentThenAShift) {
  SampleAugmentation a;
  a.rotation_rad = 90 * kDeg;  // counter-clockwise: right becomes ahead
  const Vec2 p = a.apply({1, 0});
  EXPECT_NEAR(p.x, 0.0, 1e-12);
  EXPECT_NEAR(p.y, 1.0, 1e-12);
  a.shift_m = {0.5, -2};
  const Vec2 q = a.apply({0, 3});  // ahead becomes left, then shifted
  EXPECT_NEAR(q.x, -3.0 + 0.5, 1e-12);
  EXPECT_NEAR(q.y, 0.0 - 2.0, 1e-12);
  EXPECT_TRUE(a.moves());
  EXPECT_FALSE(SampleAugmentation{}.moves());
}

TEST(WarpRaster, TheIdentityKeepsEveryByte) {
  const RasterGeometry g = raster_geometry(odd_raster());
  EXPECT_EQ(output_to_input_pixels(g, {}), (std::array<double, 6>{1, 0, 0, 0, 1, 0}));
  std::vector<std::uint8_t> in(static_cast<std::size_t>(g.rows) * g.cols * 3), out(in.size(), 7);
  Random random(3);
  for (auto& b : in) b = static_cast<std::uint8_t>(random.integer(0, 255));
  warp_raster(in, out, g, {});
  EXPECT_EQ(in, out);
  // A whole-pixel shift moves the image by exactly that many pixels, black coming in.
  SampleAugmentation right;
  right.shift_m = {1.0, 0.0};  // 2 px to the right
  warp_raster(in, out, g, right);
  for (int r = 0; r < g.rows; ++r) {
    for (int c = 0; c < g.cols; ++c) {
      for (int k = 0; k < 3; ++k) {
        const std::size_t at = (static_cast<std::size_t>(r) * g.cols + c) * 3 + k;
        const std::uint8_t want = c < 2 ? 0 : in[(static_cast<std::size_t>(r) * g.cols + c - 2) * 3 + k];
        ASSERT_EQ(out[at], want) << "row " << r << " col " << c;
      }
    }
  }
  EXPECT_THROW(warp_raster(in, in, g, right), std::invalid_argument);
}

// Pixels of colour `rgb` in an RGB raster: their mean (col, row) and count.
struct Found {
  Vec2 centre;
  int count = 0;
};
Found find_colour(std::span<const std::uint8_t> img, int rows, int cols, std::array<std::uint8_t, 3> rgb) {
  Found f;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      const std::uint8_t* p = &img[(static_cast<std::size_t>(r) * cols + c) * 3];
      if (p[0] == rgb[0] && p[1] == rgb[1] && p[2] == rgb[2]) {
        f.centre = f.centre + Vec2{static_cast<double>(c), static_cast<double>(r)};
        ++f.count;
      }
    }
  }
  if (f.count > 0) f.centre = (1.0 / f.count) * f.centre;
  return f;
}

// A 3 x 3 block of `rgb` centred on the pixel of `p` (a whole pixel in the tests).
void draw_marker(std::span<std::uint8_t> img, const RasterGeometry& g, Vec2 p, std::array<std::uint8_t, 3> rgb) {
  const Vec2 px = g.pixel_of(p);
  const int c0 = static_cast<int>(std::lround(px.x)), r0 = static_cast<int>(std::lround(px.y));
  for (int r = r0 - 1; r <= r0 + 1; ++r) {
    for (int c = c0 - 1; c <= c0 + 1; ++c) {
      if (r < 0 || r >= g.rows || c < 0 || c >= g.cols) continue;
      std::copy(rgb.begin(), rgb.end(), &img[(static_cast<std::size_t>(r) * g.cols + c) * 3]);
    }
  }
}

TEST(WarpRaster, AFuturePointsMarkerLandsOnTheTransformedPoint) {
  const RasterGeometry g = raster_geometry(odd_raster());
  // Future points on whole pixels (0.5 m grid), each its own colour, on a grey map.
  // Every draw below keeps them in view (at least 1 px from the edges).
  const std::vector<Vec2> future = {{0.0, 3.0}, {2.0, 8.0}, {-3.0, 12.5}, {4.5, 16.0}};
  std::vector<std::uint8_t> in(static_cast<std::size_t>(g.rows) * g.cols * 3, 90), out(in.size());
  auto colour = [](std::size_t i) {
    return std::array<std::uint8_t, 3>{static_cast<std::uint8_t>(200 + i), 0, static_cast<std::uint8_t>(255 - i)};
  };
  for (std::size_t i = 0; i < future.size(); ++i) draw_marker(in, g, future[i], colour(i));
  const std::vector<std::pair<double, Vec2>> draws = {
      {10 * kDeg, {0, 0}}, {-10 * kDeg, {0, 0}}, {0, {0.75, -1.25}}, {25 * kDeg, {1.1, 0.6}}, {-7 * kDeg, {0.3, 2.2}}};
  for (const auto& [rotation, shift] : draws) {
    SampleAugmentation a;
    a.rotation_rad = rotation;
    a.shift_m = shift;
    warp_raster(in, out, g, a);
    for (std::size_t i = 0; i < future.size(); ++i) {
      const Found f = find_colour(out, g.rows, g.cols, colour(i));
      const Vec2 want = g.pixel_of(a.apply(future[i]));
      ASSERT_GE(f.count, 5) << "marker " << i << " lost at rotation " << rotation / kDeg;
      EXPECT_LE((f.centre - want).norm(), 1.0)
          << "marker " << i << " at (" << f.centre.x << ", " << f.centre.y << "), the transformed future point at ("
          << want.x << ", " << want.y << ") px; rotation " << rotation / kDeg << " deg, shift (" << shift.x << ", "
          << shift.y << ") m";
    }
    // Black comes in where the source lies outside: a 25 degree turn about the agent
    // brings a corner in from beyond the image.
    if (rotation > 20 * kDeg) {
      EXPECT_GT(find_colour(out, g.rows, g.cols, {0, 0, 0}).count, 0);
    }
  }
}

TEST(DrawAugmentation, IsAFunctionOfSeedEpochAndSample) {
  config::AugmentationConfig o;
  o.max_rotation_deg = 10;
  o.max_shift_lateral_m = 0.5;
  o.max_shift_longitudinal_m = 1.0;
  o.history_dropout = 0.5;
  o.state_dropout = 0.5;
  auto same = [](const SampleAugmentation& a, const SampleAugmentation& b) {
    return a.rotation_rad == b.rotation_rad && a.shift_m == b.shift_m && a.drop_history == b.drop_history &&
           a.drop_state == b.drop_state;
  };
  const SampleAugmentation a = draw_augmentation(o, 7, 2, 13);
  EXPECT_TRUE(same(a, draw_augmentation(o, 7, 2, 13)));
  EXPECT_FALSE(same(a, draw_augmentation(o, 7, 3, 13)));
  EXPECT_FALSE(same(a, draw_augmentation(o, 8, 2, 13)));
  EXPECT_FALSE(same(a, draw_augmentation(o, 7, 2, 14)));
  // Turning one option on or off leaves the other draws alone.
  config::AugmentationConfig no_state = o;
  no_state.state_dropout = 0;
  const SampleAugmentation b = draw_augmentation(no_state, 7, 2, 13);
  EXPECT_EQ(b.rotation_rad, a.rotation_rad);
  EXPECT_EQ(b.shift_m, a.shift_m);
  EXPECT_EQ(b.drop_history, a.drop_history);
  EXPECT_FALSE(b.drop_state);
  // All off: nothing.
  const SampleAugmentation off = draw_augmentation({}, 7, 2, 13);
  EXPECT_FALSE(off.moves() || off.drop_history || off.drop_state);
}

TEST(DrawAugmentation, RatesAndRangesAreTheConfigs) {
  // Fixed seed: the counts are fixed numbers, so this cannot flake; the bounds are 5
  // binomial standard deviations, so that only a wrong rate fails.
  config::AugmentationConfig o;
  o.max_rotation_deg = 10;
  o.max_shift_lateral_m = 0.5;
  o.max_shift_longitudinal_m = 2.0;
  o.transform_probability = 0.6;
  o.history_dropout = 0.2;
  o.state_dropout = 0.3;
  const int n = 20000;
  int moved = 0, history = 0, state = 0, both = 0, small_rotation = 0, right = 0;
  double max_rotation = 0, max_lateral = 0, max_longitudinal = 0;
  for (int i = 0; i < n; ++i) {
    const SampleAugmentation a = draw_augmentation(o, 42, i % 3, static_cast<std::size_t>(i));
    moved += a.moves();
    history += a.drop_history;
    state += a.drop_state;
    both += a.drop_history && a.drop_state;
    if (a.moves()) {
      small_rotation += std::abs(a.rotation_rad) < 5 * kDeg;
      right += a.shift_m.x > 0;
    }
    max_rotation = std::max(max_rotation, std::abs(a.rotation_rad));
    max_lateral = std::max(max_lateral, std::abs(a.shift_m.x));
    max_longitudinal = std::max(max_longitudinal, std::abs(a.shift_m.y));
  }
  auto within = [n](int count, double p) {
    const double sd = std::sqrt(n * p * (1 - p));
    return std::abs(count - n * p) <= 5 * sd;
  };
  EXPECT_TRUE(within(moved, 0.6)) << moved;
  EXPECT_TRUE(within(history, 0.2)) << history;
  EXPECT_TRUE(within(state, 0.3)) << state;
  EXPECT_TRUE(within(both, 0.2 * 0.3)) << both;  // independent draws
  // Uniform over the range: half the rotations under half the maximum, half the shifts
  // to the right; none beyond the maximum, and the maximum nearly reached.
  EXPECT_LE(std::abs(small_rotation - moved / 2.0), 5 * std::sqrt(moved * 0.25)) << small_rotation << " of " << moved;
  EXPECT_LE(std::abs(right - moved / 2.0), 5 * std::sqrt(moved * 0.25)) << right << " of " << moved;
  EXPECT_LE(max_rotation, 10 * kDeg);
  EXPECT_GT(max_rotation, 9.9 * kDeg);
  EXPECT_LE(max_lateral, 0.5);
  EXPECT_GT(max_lateral, 0.49);
  EXPECT_LE(max_longitudinal, 2.0);
  EXPECT_GT(max_longitudinal, 1.98);
}

TEST(WithoutDynamics, MarksAccelerationAndYawRateUnknown) {
  data::ModelKinematics k{3.5f, 1.25f, -0.2f, 1.0f, 1.0f, 1.0f};
  const auto d = without_dynamics(k);
  EXPECT_EQ(d.speed_mps, 3.5f);
  EXPECT_EQ(d.speed_valid, 1.0f);
  EXPECT_EQ(d.acceleration_mps2, 0.0f);
  EXPECT_EQ(d.acceleration_valid, 0.0f);
  EXPECT_EQ(d.heading_change_rate_radps, 0.0f);
  EXPECT_EQ(d.heading_change_rate_valid, 0.0f);
}

// ---------------------------------------------------------------------------------------
// The loader.

// Samples with futures well inside odd_raster() whatever the draw of everything_on():
// about (0.25 t k, 1.5 t k) m for t = 1..12, k in [0.5, 0.96] per sample, on the 0.5 m
// pixel grid (so that a marker is centred on its point); every sample's kinematics known.
std::vector<data::AgentSample> marker_samples(int n) {
  auto samples = testing::synthetic_samples(n, 5);
  for (int i = 0; i < n; ++i) {
    auto& s = samples[i];
    s.speed_mps = 1.0 + 0.1 * i;
    s.acceleration_mps2 = 0.5;
    s.heading_change_rate_radps = 0.1;
    const double k = 0.5 + 0.02 * i;
    for (int t = 1; t <= testing::kTinyHorizon; ++t) {
      s.future_agent[t - 1] = {0.5 * std::round(0.5 * t * k), 0.5 * std::round(3.0 * t * k)};
    }
  }
  return samples;
}

constexpr std::array<std::uint8_t, 3> kMarker = {255, 0, 255};
constexpr std::array<std::uint8_t, 3> kHistoryMark = {0, 255, 0};  // what only the full raster has

// A grey map with the marker at the last future point; `history` adds a green pixel at
// (0, 0) (as a rasterizer with history_s > 0 would draw more than one without).
RenderFn marker_render(const RasterGeometry& g, bool history) {
  return [g, history](const data::AgentSample& s, std::span<std::uint8_t> rgb) {
    std::fill(rgb.begin(), rgb.end(), 90);
    draw_marker(rgb, g, s.future_agent.back(), kMarker);
    if (history) std::copy(kHistoryMark.begin(), kHistoryMark.end(), rgb.begin());
  };
}

// Batch image j back to 8-bit HWC RGB.
std::vector<std::uint8_t> image_of(const Batch& b, std::size_t j, int rows, int cols) {
  const std::size_t plane = static_cast<std::size_t>(rows) * cols;
  std::vector<std::uint8_t> rgb(plane * 3);
  const float* chw = b.images.data() + j * 3 * plane;
  for (std::size_t p = 0; p < plane; ++p) {
    for (std::size_t c = 0; c < 3; ++c) rgb[p * 3 + c] = static_cast<std::uint8_t>(std::lround(chw[c * plane + p] * 255));
  }
  return rgb;
}

LoaderOptions augmented_options(const RasterGeometry& g, const config::AugmentationConfig& a, int threads, int epoch) {
  LoaderOptions o;
  o.rows = g.rows;
  o.cols = g.cols;
  o.horizon_points = testing::kTinyHorizon;
  o.threads = threads;
  o.prefetch_batches = 2;
  o.augmentation = {.options = a, .seed = 11, .epoch = epoch, .raster = g,
                    .render_without_history = marker_render(g, false)};
  return o;
}

std::vector<Batch> all_batches(const std::vector<data::AgentSample>& samples, RenderFn render,
                               std::vector<std::vector<std::size_t>> jobs, const LoaderOptions& o) {
  BatchLoader loader(samples, std::move(render), std::move(jobs), o);
  std::vector<Batch> out;
  while (auto b = loader.next()) out.push_back(std::move(*b));
  return out;
}

config::AugmentationConfig everything_on() {
  config::AugmentationConfig a;
  a.max_rotation_deg = 20;
  a.max_shift_lateral_m = 1.0;
  a.max_shift_longitudinal_m = 1.5;
  a.transform_probability = 0.8;
  a.history_dropout = 0.4;
  a.state_dropout = 0.4;
  return a;
}

TEST(AugmentingLoader, TheFutureMovesWithTheRasterAndDropoutsAreTheDraws) {
  const RasterGeometry g = raster_geometry(odd_raster());
  const auto samples = marker_samples(24);
  const config::AugmentationConfig a = everything_on();
  const int epoch = 1;
  const auto jobs = epoch_batches(samples.size(), 4, 3, epoch, {.shuffle = true, .drop_last = true});
  const auto batches = all_batches(samples, marker_render(g, true), jobs, augmented_options(g, a, 2, epoch));
  int moved = 0, dropped_history = 0, dropped_state = 0;
  for (const Batch& b : batches) {
    for (std::size_t j = 0; j < b.samples.size(); ++j) {
      const std::size_t i = b.samples[j];
      const data::AgentSample& s = samples[i];
      const SampleAugmentation draw = draw_augmentation(a, 11, epoch, i);
      // The future: T(future), point by point.
      for (int t = 0; t < testing::kTinyHorizon; ++t) {
        const Vec2 want = draw.apply(s.future_agent[t]);
        EXPECT_FLOAT_EQ(b.future[(j * testing::kTinyHorizon + t) * 2], static_cast<float>(want.x));
        EXPECT_FLOAT_EQ(b.future[(j * testing::kTinyHorizon + t) * 2 + 1], static_cast<float>(want.y));
      }
      // The raster: the marker drawn at the last future point is at the batch's last
      // future point, within a pixel.
      const auto rgb = image_of(b, j, g.rows, g.cols);
      const Found f = find_colour(rgb, g.rows, g.cols, kMarker);
      const float* last = &b.future[(j * testing::kTinyHorizon + testing::kTinyHorizon - 1) * 2];
      const Vec2 want = g.pixel_of({last[0], last[1]});
      ASSERT_GE(f.count, 5) << s.token();
      EXPECT_LE((f.centre - want).norm(), 1.0) << "sample " << i << ": marker at (" << f.centre.x << ", "
                                               << f.centre.y << "), future at (" << want.x << ", " << want.y << ")";
      // History dropout: the raster without history (no green pixel at (0, 0) before the
      // warp; moved images lose it off the edge anyway, so only unmoved ones are checked).
      if (!draw.moves()) {
        const bool has_history = rgb[0] == kHistoryMark[0] && rgb[1] == kHistoryMark[1] && rgb[2] == kHistoryMark[2];
        EXPECT_EQ(has_history, !draw.drop_history) << "sample " << i;
      }
      // State dropout: speed kept, acceleration and yaw rate 0 with flag 0.
      const float* st = &b.state[j * kStateSize];
      EXPECT_EQ(st[0], static_cast<float>(*s.speed_mps));
      EXPECT_EQ(st[3], 1.0f);
      EXPECT_EQ(st[1], draw.drop_state ? 0.0f : 0.5f);
      EXPECT_EQ(st[4], draw.drop_state ? 0.0f : 1.0f);
      EXPECT_EQ(st[2], draw.drop_state ? 0.0f : 0.1f);
      EXPECT_EQ(st[5], draw.drop_state ? 0.0f : 1.0f);
      moved += draw.moves();
      dropped_history += draw.drop_history;
      dropped_state += draw.drop_state;
    }
  }
  // The fixture exercises each path (fixed seed: these counts are fixed).
  EXPECT_GT(moved, 0);
  EXPECT_LT(moved, 24);
  EXPECT_GT(dropped_history, 0);
  EXPECT_GT(dropped_state, 0);
}

TEST(AugmentingLoader, IsTheSameWhateverTheThreadsOrTheBatchASampleFallsIn) {
  const RasterGeometry g = raster_geometry(odd_raster());
  const auto samples = marker_samples(20);
  const config::AugmentationConfig a = everything_on();
  const auto jobs = epoch_batches(samples.size(), 4, 3, 2, {.shuffle = true, .drop_last = true});
  const auto one = all_batches(samples, marker_render(g, true), jobs, augmented_options(g, a, 1, 2));
  const auto four = all_batches(samples, marker_render(g, true), jobs, augmented_options(g, a, 4, 2));
  ASSERT_EQ(one.size(), four.size());
  for (std::size_t k = 0; k < one.size(); ++k) {
    EXPECT_EQ(one[k].samples, four[k].samples);
    EXPECT_EQ(one[k].images, four[k].images) << "batch " << k;
    EXPECT_EQ(one[k].future, four[k].future) << "batch " << k;
    EXPECT_EQ(one[k].state, four[k].state) << "batch " << k;
  }
  // The same samples in other batches (one per batch, in order): each sample's image and
  // future as before.
  std::vector<std::vector<std::size_t>> singles;
  for (const auto& job : jobs) {
    for (std::size_t i : job) singles.push_back({i});
  }
  const auto split = all_batches(samples, marker_render(g, true), singles, augmented_options(g, a, 3, 2));
  const std::size_t image_floats = 3 * static_cast<std::size_t>(g.rows) * g.cols;
  std::size_t k = 0;
  for (const Batch& b : one) {
    for (std::size_t j = 0; j < b.samples.size(); ++j, ++k) {
      ASSERT_EQ(split[k].samples[0], b.samples[j]);
      EXPECT_TRUE(std::equal(split[k].images.begin(), split[k].images.end(), b.images.begin() + j * image_floats))
          << "sample " << b.samples[j];
      EXPECT_TRUE(std::equal(split[k].future.begin(), split[k].future.end(),
                             b.future.begin() + j * testing::kTinyHorizon * 2));
    }
  }
  // Another epoch draws otherwise.
  const auto next_epoch = all_batches(samples, marker_render(g, true), jobs, augmented_options(g, a, 2, 3));
  bool differs = false;
  for (std::size_t b = 0; b < one.size(); ++b) differs |= one[b].future != next_epoch[b].future;
  EXPECT_TRUE(differs);
}

TEST(AugmentingLoader, OffIsTheLoaderWithoutAugmentation) {
  const RasterGeometry g = raster_geometry(odd_raster());
  const auto samples = marker_samples(12);
  const auto jobs = epoch_batches(samples.size(), 4, 3, 0, {.shuffle = true, .drop_last = true});
  LoaderOptions plain = augmented_options(g, {}, 2, 0);
  plain.augmentation = {};
  const auto without = all_batches(samples, marker_render(g, true), jobs, plain);
  // Ranges of 0 with probability 1, and dropouts of 0: the same bytes.
  config::AugmentationConfig zero;
  zero.transform_probability = 1.0;
  const auto with = all_batches(samples, marker_render(g, true), jobs, augmented_options(g, zero, 2, 0));
  ASSERT_EQ(without.size(), with.size());
  for (std::size_t k = 0; k < with.size(); ++k) {
    EXPECT_EQ(with[k].images, without[k].images);
    EXPECT_EQ(with[k].future, without[k].future);
    EXPECT_EQ(with[k].state, without[k].state);
  }
}

TEST(AugmentingLoader, RefusesWhatItCannotHonour) {
  const RasterGeometry g = raster_geometry(odd_raster());
  const auto samples = marker_samples(4);
  const std::vector<std::vector<std::size_t>> jobs = {{0, 1}};
  config::AugmentationConfig history;
  history.history_dropout = 0.1;
  LoaderOptions o = augmented_options(g, history, 1, 0);
  o.augmentation.render_without_history = {};
  EXPECT_NE(o.validate().find("render_without_history"), std::string::npos) << o.validate();
  EXPECT_THROW(BatchLoader(samples, marker_render(g, true), jobs, o), std::invalid_argument);
  config::AugmentationConfig turn;
  turn.max_rotation_deg = 5;
  LoaderOptions other = augmented_options(g, turn, 1, 0);
  other.augmentation.raster.cols = g.cols + 1;  // not the loader's size
  EXPECT_NE(other.validate().find("must be the loader's raster size 60x40"), std::string::npos) << other.validate();
  LoaderOptions bad = augmented_options(g, turn, 1, 0);
  bad.augmentation.options.max_rotation_deg = 200;
  EXPECT_EQ(bad.validate(), "augmentation.max_rotation_deg = 200: must be in [0, 180] (degrees either way)");
}

// ---------------------------------------------------------------------------------------
// The trainer: only the fitted split is augmented.

// A render that records which tokens it drew.
struct Recorder {
  std::mutex mutex;
  std::set<std::string> tokens;
  RenderFn render() {
    return [this](const data::AgentSample& s, std::span<std::uint8_t> rgb) {
      testing::synthetic_render(s, rgb);
      std::lock_guard lock(mutex);
      tokens.insert(s.token());
    };
  }
};

TEST(TrainOnWithAugmentation, AugmentsTheFittedSplitOnlyAndValidatesTheSelectionSplitAsIs) {
  Recorder full, without_history;
  TrainInputs in = testing::tiny_inputs(8, 11, 4);
  in.render = full.render();
  in.render_without_history = without_history.render();
  in.make_model = testing::make_tiny_model;
  TrainConfig c = testing::tiny_config();
  c.epochs = 1;
  c.checkpoint_every_steps = 0;
  c.augmentation.max_rotation_deg = 10;
  c.augmentation.max_shift_longitudinal_m = 1.0;
  c.augmentation.history_dropout = 1.0;  // every training raster without history
  c.augmentation.state_dropout = 1.0;
  set_compute_threads(c.threads);
  RunOptions run;
  run.show_progress = false;
  const auto dir = covernet::testing::temp_dir("train_augmented");
  const TrainResult r = train_on(c, in, dir, run);
  EXPECT_EQ(r.epochs_done, 1);
  std::set<std::string> train_tokens, val_tokens;
  for (const auto& s : in.train_samples) train_tokens.insert(s.token());
  for (const auto& s : in.val_samples) val_tokens.insert(s.token());
  EXPECT_EQ(without_history.tokens, train_tokens);  // batch 4, 8 samples: every one, each epoch
  EXPECT_EQ(full.tokens, val_tokens);  // the selection split only, with its history
  // The checkpoint's config keeps the augmentation (a resume must not change it).
  EXPECT_EQ(load_checkpoint_model(r.last_checkpoint, testing::make_tiny_model).config.augmentation, c.augmentation);
  // History dropout with no raster source without history: refused before any work.
  in.render_without_history = {};
  EXPECT_THROW(train_on(c, in, covernet::testing::temp_dir("train_augmented_refused"), run), std::invalid_argument);
}

// train() on real data: the real rasterizer, a second one without history for history
// dropout, MTP on the tiny backbone, every option on.
TEST(TrainWithAugmentation, RunsOnASyntheticWorldWithEveryOptionOn) {
  const auto dir = covernet::testing::temp_dir("train_augmented_world");
  synth::SynthOptions world;
  world.out = dir / "world";
  world.scenes = 2;
  world.maps = 1;
  world.val_fraction = 0.5;
  world.traffic.scene_seconds = 10.0;
  world.traffic.vehicles = 4;
  world.traffic.pedestrians = 0;
  world.write_map_masks = false;
  world.show_progress = false;
  synth::generate_dataroot(world);
  const nlohmann::json j = {
      {"model", {{"kind", "mtp"}, {"num_modes", 3}, {"backbone", "tiny"}, {"input_rows", 32}, {"input_cols", 32}}},
      {"data", {{"dataroot", world.out.string()}, {"version", world.version}, {"train_split", "train"},
                {"val_split", "val"}, {"max_train_samples", 8}, {"max_val_samples", 4}}},
      {"raster", {{"resolution_m", 1.0}, {"meters_ahead", 24}, {"meters_behind", 8}, {"meters_left", 16},
                  {"meters_right", 16}}},
      {"augmentation", {{"max_rotation_deg", 10}, {"max_shift_lateral_m", 0.5}, {"max_shift_longitudinal_m", 1.0},
                        {"history_dropout", 0.5}, {"state_dropout", 0.5}}},
      {"optimizer", {{"lr", 1e-3}}},
      {"batch_size", 4},
      {"epochs", 1},
      {"threads", 1},
      {"loader_threads", 2}};
  const TrainConfig c = parse_train_config(j, "cfg.json");
  set_compute_threads(c.threads);
  RunOptions run;
  run.show_progress = false;
  const TrainResult r = train(c, dir / "run", run);
  EXPECT_EQ(r.epochs_done, 1);
  EXPECT_EQ(r.steps_done, 2);
  EXPECT_EQ(load_checkpoint_model(r.best_checkpoint).config.augmentation, c.augmentation);
}

}  // namespace
}  // namespace covernet::train
