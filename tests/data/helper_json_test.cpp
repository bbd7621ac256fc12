#include "covernet/data/nuscenes/helper_json.hpp"

#include <gtest/gtest.h>

namespace covernet::data::nuscenes {
namespace {

TEST(HelperJson, HasTheReferenceKeysAndNullForUnknown) {
  AgentSample s;
  s.instance_token = "i";
  s.sample_token = "s";
  s.category = "vehicle.bus.rigid";
  s.map_name = "singapore-onenorth";
  s.translation = {1, 2, 3};
  s.rotation = {0.5, 0.5, 0.5, 0.5};
  s.past_agent = {{1, -2}};
  s.past_global = {{3, 4}};
  s.speed_mps = 2.5;
  s.heading_change_rate_radps = -0.25;
  const nlohmann::json j = helper_record_json(s);
  EXPECT_EQ(j.size(), 13u);
  EXPECT_EQ(j.at("past_2s_agent"), nlohmann::json::parse("[[1.0, -2.0]]"));
  EXPECT_EQ(j.at("past_2s_global"), nlohmann::json::parse("[[3.0, 4.0]]"));
  EXPECT_EQ(j.at("future_6s_agent"), nlohmann::json::array());
  EXPECT_EQ(j.at("future_6s_global"), nlohmann::json::array());
  EXPECT_EQ(j.at("velocity"), 2.5);
  EXPECT_TRUE(j.at("acceleration").is_null());
  EXPECT_EQ(j.at("heading_change_rate"), -0.25);
  EXPECT_EQ(j.at("rotation"), nlohmann::json::parse("[0.5, 0.5, 0.5, 0.5]"));
  EXPECT_EQ(j.at("translation"), nlohmann::json::parse("[1.0, 2.0, 3.0]"));
  EXPECT_EQ(j.at("map"), "singapore-onenorth");
  EXPECT_EQ(j.at("category"), "vehicle.bus.rigid");
  EXPECT_EQ(j.at("instance"), "i");
  EXPECT_EQ(j.at("sample"), "s");
}

}  // namespace
}  // namespace covernet::data::nuscenes
