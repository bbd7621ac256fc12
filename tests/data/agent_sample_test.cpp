#include "covernet/data/agent_sample.hpp"

#include <gtest/gtest.h>

#include <cmath>

namespace covernet::data {
namespace {

TEST(AgentSample, TokenJoinsInstanceAndSample) {
  AgentSample s;
  s.instance_token = "abc";
  s.sample_token = "def";
  EXPECT_EQ(s.token(), "abc_def");
}

TEST(ModelKinematics, UnknownBecomesZeroWithAFlag) {
  AgentSample s;
  s.speed_mps = 8.5;
  s.heading_change_rate_radps = NAN;  // defensively treated like unknown
  const ModelKinematics k = model_input_kinematics(s);
  EXPECT_EQ(k.speed_mps, 8.5f);
  EXPECT_EQ(k.speed_valid, 1.0f);
  EXPECT_EQ(k.acceleration_mps2, 0.0f);
  EXPECT_EQ(k.acceleration_valid, 0.0f);
  EXPECT_EQ(k.heading_change_rate_radps, 0.0f);
  EXPECT_EQ(k.heading_change_rate_valid, 0.0f);
}

}  // namespace
}  // namespace covernet::data
