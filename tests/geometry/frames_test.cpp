#include "covernet/geometry/frames.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>

#include "../support/test_paths.hpp"

namespace covernet::geometry {
namespace {

constexpr double kPi = std::numbers::pi;

void expect_near(Vec2 actual, Vec2 expected, double tol = 1e-12) {
  EXPECT_NEAR(actual.x, expected.x, tol);
  EXPECT_NEAR(actual.y, expected.y, tol);
}

TEST(AgentFrame, EastFacingAgent) {
  // Heading east: ahead is +x global, the right-hand side is -y global.
  const AgentFrame frame({10, 20}, 0.0);
  expect_near(frame.to_local({11, 20}), {0, 1});
  expect_near(frame.to_local({10, 19}), {1, 0});
  expect_near(frame.to_local({8, 23}), {-3, -2});
  EXPECT_NEAR(frame.yaw_to_local(0.0), kPi / 2, 1e-12);
}

TEST(AgentFrame, NorthAndSouthWestFacingAgents) {
  const AgentFrame north({0, 0}, kPi / 2);
  expect_near(north.to_local({0, 5}), {0, 5});
  expect_near(north.to_local({2, 0}), {2, 0});
  // Heading 225 deg (south-west): ahead is (-1, -1)/sqrt 2, right is (-1, 1)/sqrt 2.
  const AgentFrame sw({1, 1}, -3 * kPi / 4);
  expect_near(sw.to_local({0, 0}), {0, std::sqrt(2.0)});
  expect_near(sw.to_local({0, 2}), {std::sqrt(2.0), 0});
  EXPECT_NEAR(sw.yaw_to_local(-3 * kPi / 4), kPi / 2, 1e-12);
  EXPECT_NEAR(sw.yaw_to_local(3 * kPi / 4), 0.0, 1e-12);  // north-west: its right-hand side
}

TEST(AgentFrame, RoundTrips) {
  const AgentFrame frame({-3.5, 1200.25}, 2.1);
  for (Vec2 p : {Vec2{0, 0}, Vec2{5, -7}, Vec2{-1200, 3}}) {
    expect_near(frame.to_global(frame.to_local(p)), p, 1e-9);
    expect_near(frame.to_local(frame.to_global(p)), p, 1e-9);
  }
}

TEST(AgentFrame, FromQuaternionUsesDevkitYaw) {
  const AgentFrame a({0, 0}, Quaternion::from_yaw(0.4));
  const AgentFrame b({0, 0}, 0.4);
  expect_near(a.to_local({3, 4}), b.to_local({3, 4}));
}

// The devkit's own numbers: for every scene-0103 token, its agent-frame past and future
// are our to_local of its global past and future (reference made with the devkit).
TEST(AgentFrame, EqualsDevkitOnScene0103) {
  COVERNET_REQUIRE_SHARED("reference/helper_scene-0103.json");
  std::ifstream in(covernet::testing::shared_data() / "reference/helper_scene-0103.json");
  const nlohmann::json ref = nlohmann::json::parse(in);
  ASSERT_EQ(ref.size(), 43u);
  std::size_t points = 0;
  for (const auto& [token, rec] : ref.items()) {
    const auto& t = rec.at("translation");
    const auto& r = rec.at("rotation");
    const AgentFrame frame({t[0].get<double>(), t[1].get<double>()},
                           Quaternion{r[0].get<double>(), r[1].get<double>(), r[2].get<double>(),
                                      r[3].get<double>()});
    for (const auto& [global_key, agent_key] :
         {std::pair{"past_2s_global", "past_2s_agent"}, std::pair{"future_6s_global", "future_6s_agent"}}) {
      const auto& g = rec.at(global_key);
      const auto& a = rec.at(agent_key);
      ASSERT_EQ(g.size(), a.size()) << token;
      for (std::size_t i = 0; i < g.size(); ++i) {
        const Vec2 local = frame.to_local({g[i][0].get<double>(), g[i][1].get<double>()});
        EXPECT_NEAR(local.x, a[i][0].get<double>(), 1e-9) << token << " " << agent_key << " " << i;
        EXPECT_NEAR(local.y, a[i][1].get<double>(), 1e-9) << token << " " << agent_key << " " << i;
        const Vec2 back = frame.to_global({a[i][0].get<double>(), a[i][1].get<double>()});
        EXPECT_NEAR(back.x, g[i][0].get<double>(), 1e-9) << token;
        EXPECT_NEAR(back.y, g[i][1].get<double>(), 1e-9) << token;
        ++points;
      }
    }
  }
  EXPECT_GT(points, 400u);
}

}  // namespace
}  // namespace covernet::geometry
