#pragma once
// What the CLI reads from the process environment, in one place: the libraries take these
// as values and never call getenv themselves.

#include "covernet/config/distributed_env.hpp"

namespace covernet::cli {

// RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT (config::parse_distributed_env).
config::DistributedEnv distributed_env_from_environment();

// COVERNET_EXPERIMENT_WAIT_S: how long a follower rank of `covernet experiment` waits for
// each of rank 0's stage records (default 6 h). InputError for a value that is not a
// number >= 0.
double experiment_follower_wait_s();

}  // namespace covernet::cli
