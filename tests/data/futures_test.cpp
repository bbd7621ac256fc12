#include "covernet/data/nuscenes/futures.hpp"

#include <gtest/gtest.h>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "tiny_dataroot.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;
using covernet::testing::TinyWorld;

TEST(Futures, KeepsFullFuturesSkipsShortOnesAndZeroesUnknownStates) {
  const fs::path dir = covernet::testing::temp_dir("data_futures");
  TinyWorld().write(dir);
  const Tables t = Tables::load(dir, "v1.0-tiny");
  const PredictHelper h(t);
  FutureSetOptions options;
  options.horizon = 2;
  options.future_s = 1.0;
  // Agent 0: futures at 0.5, 1.0 s (full). Agent 2 (t = 1 s): the next sample is 2 s
  // away, nothing within 1.15 s (short). Agent 3 (t = 3 s): 3.5, 4.0 s (full), but its
  // speed and acceleration are unknown (2 s since its previous annotation).
  const SplitFutures f = collect_futures(h, {TinyWorld::agent(0), TinyWorld::agent(2), TinyWorld::agent(3)}, options);
  ASSERT_EQ(f.tokens, (std::vector<std::string>{TinyWorld::agent(0), TinyWorld::agent(3)}));
  EXPECT_EQ(f.skipped_short, 1u);
  ASSERT_EQ(f.futures.size(), 2u * 2 * 2);
  // Agent 0 faces east at the origin: (5, 0) and (11, 1) global are (0, 5), (-1, 11).
  EXPECT_NEAR(f.futures[0], 0.0f, 1e-6);
  EXPECT_NEAR(f.futures[1], 5.0f, 1e-6);
  EXPECT_NEAR(f.futures[2], -1.0f, 1e-6);
  EXPECT_NEAR(f.futures[3], 11.0f, 1e-6);
  ASSERT_EQ(f.states.size(), 6u);
  // Agent 0 has no previous annotation: all three unknown -> 0. Agent 3: speed and
  // acceleration unknown (gap), heading change rate too (same rule).
  for (float v : f.states) EXPECT_EQ(v, 0.0f);
  EXPECT_EQ(f.unknown_states, (std::array<std::size_t, 3>{2, 2, 2}));
  // Agent 4 (t = 3.5 s; one point left) has everything but acceleration.
  options.horizon = 1;
  const SplitFutures g = collect_futures(h, {TinyWorld::agent(4)}, options);
  ASSERT_EQ(g.states.size(), 3u);
  EXPECT_NEAR(g.states[0], 12.0f, 1e-5);
  EXPECT_EQ(g.states[1], 0.0f);
  EXPECT_NEAR(g.states[2], (3.1 - 0.3) / 0.5, 1e-5);
  EXPECT_EQ(g.unknown_states, (std::array<std::size_t, 3>{0, 1, 0}));
  fs::remove_all(dir);
}

TEST(Futures, KeepsOnlyAgentsOnTheMapsAskedFor) {
  // Every sample of the tiny world is on "boston-seaport".
  const fs::path dir = covernet::testing::temp_dir("data_futures_maps");
  TinyWorld().write(dir);
  const Tables t = Tables::load(dir, "v1.0-tiny");
  const PredictHelper h(t);
  FutureSetOptions options;
  options.horizon = 2;
  options.future_s = 1.0;
  const std::vector<std::string> tokens = {TinyWorld::agent(0), TinyWorld::agent(3)};
  options.only_maps = {"boston-seaport"};
  EXPECT_EQ(collect_futures(h, tokens, options).tokens.size(), 2u);
  options.only_maps = {"singapore-onenorth"};
  SplitFutures none = collect_futures(h, tokens, options);
  EXPECT_TRUE(none.tokens.empty());
  EXPECT_EQ(none.skipped_map, 2u);
  options.only_maps.clear();
  options.except_maps = {"boston-seaport"};
  none = collect_futures(h, tokens, options);
  EXPECT_TRUE(none.tokens.empty());
  EXPECT_EQ(none.skipped_map, 2u);
  options.except_maps = {"singapore-onenorth"};
  EXPECT_EQ(collect_futures(h, tokens, options).tokens.size(), 2u);
  fs::remove_all(dir);
}

TEST(Futures, OptionsAreValidated) {
  FutureSetOptions o;
  EXPECT_EQ(o.validate(), "");
  o.horizon = 13;
  EXPECT_NE(o.validate().find("horizon = 13"), std::string::npos);
  o.horizon = 0;
  EXPECT_NE(o.validate().find("horizon = 0"), std::string::npos);
}

}  // namespace
}  // namespace covernet::data::nuscenes
