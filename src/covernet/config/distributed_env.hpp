#pragma once
// The process group a run belongs to, as torchrun describes it in the environment: RANK,
// WORLD_SIZE, MASTER_ADDR, MASTER_PORT. Libraries take it as a value; only the entry
// point (the CLI) reads the environment, through parse_distributed_env.

#include <functional>
#include <string>

namespace covernet::config {

struct DistributedEnv {
  int rank = 0, world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;  // torchrun's default
  // LOCAL_RANK: the process's index on its machine; with CUDA, device auto (or cuda
  // without an index) is cuda:local_rank, one process per GPU.
  int local_rank = 0;
  bool is_main() const { return rank == 0; }

  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

// A variable's value, nullptr when unset (std::getenv's contract).
using EnvironmentLookup = std::function<const char*(const char* name)>;

// From RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT, LOCAL_RANK as `lookup` gives them; absent
// WORLD_SIZE (or 1) is a single process. InputError naming the variable for a malformed
// or out-of-range value, or WORLD_SIZE > 1 without MASTER_ADDR / MASTER_PORT.
DistributedEnv parse_distributed_env(const EnvironmentLookup& lookup);

}  // namespace covernet::config
