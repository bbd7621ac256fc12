#include "covernet/config/distributed_env.hpp"

#include <gtest/gtest.h>

#include <map>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"

namespace covernet::config {
namespace {

EnvironmentLookup env(std::map<std::string, std::string> vars) {
  return [vars = std::move(vars)](const char* name) -> const char* {
    const auto it = vars.find(name);
    return it == vars.end() ? nullptr : it->second.c_str();
  };
}

std::string error_of(std::map<std::string, std::string> vars) {
  return testing::input_error_of([&] { parse_distributed_env(env(std::move(vars))); }, "no error");
}

TEST(DistributedEnv, NoVariablesIsOneProcess) {
  const DistributedEnv e = parse_distributed_env(env({}));
  EXPECT_EQ(e.rank, 0);
  EXPECT_EQ(e.world_size, 1);
  EXPECT_TRUE(e.is_main());
  EXPECT_EQ(e.validate(), "");
}

TEST(DistributedEnv, ReadsTorchrunsVariables) {
  const DistributedEnv e = parse_distributed_env(
      env({{"RANK", "1"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "10.0.0.1"}, {"MASTER_PORT", "29600"}}));
  EXPECT_EQ(e.rank, 1);
  EXPECT_EQ(e.world_size, 2);
  EXPECT_EQ(e.master_addr, "10.0.0.1");
  EXPECT_EQ(e.master_port, 29600);
  EXPECT_EQ(e.local_rank, 0);  // absent: 0
  EXPECT_FALSE(e.is_main());
  const DistributedEnv l = parse_distributed_env(
      env({{"RANK", "3"}, {"LOCAL_RANK", "1"}, {"WORLD_SIZE", "4"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}));
  EXPECT_EQ(l.local_rank, 1);
  EXPECT_EQ(error_of({{"WORLD_SIZE", "2"}, {"LOCAL_RANK", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}),
            "environment variable LOCAL_RANK=\"2\": expected an integer in [0, 1]");
}

TEST(DistributedEnv, BadValuesNameTheVariable) {
  EXPECT_EQ(error_of({{"WORLD_SIZE", "two"}}), "environment variable WORLD_SIZE=\"two\": expected an integer in [1, 65536]");
  EXPECT_EQ(error_of({{"WORLD_SIZE", "2"}, {"RANK", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "1"}}),
            "environment variable RANK=\"2\": expected an integer in [0, 1]");
  EXPECT_EQ(error_of({{"WORLD_SIZE", "2"}, {"MASTER_PORT", "1"}}), "WORLD_SIZE=2 but MASTER_ADDR is not set");
  EXPECT_EQ(error_of({{"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}}), "WORLD_SIZE=2 but MASTER_PORT is not set");
  EXPECT_EQ(error_of({{"WORLD_SIZE", "2"}, {"MASTER_ADDR", "h"}, {"MASTER_PORT", "70000"}}),
            "environment variable MASTER_PORT=\"70000\": expected an integer in [1, 65535]");
}

TEST(DistributedEnv, ValidateNamesFieldValueAndRule) {
  EXPECT_EQ((DistributedEnv{2, 2, "h", 1}).validate(), "rank = 2: must be in [0, world_size - 1] = [0, 1]");
  EXPECT_EQ((DistributedEnv{0, 0, "h", 1}).validate(), "world_size = 0: must be >= 1");
  EXPECT_EQ((DistributedEnv{0, 1, "h", 0}).validate(), "master_port = 0: must be in [1, 65535]");
  EXPECT_EQ((DistributedEnv{0, 2, "h", 1, 2}).validate(), "local_rank = 2: must be in [0, world_size - 1]");
}

}  // namespace
}  // namespace covernet::config
