#include "covernet/config/distributed_env.hpp"

#include <cerrno>
#include <cstdlib>

#include "covernet/core/error.hpp"

namespace covernet::config {

namespace {

int env_int(const EnvironmentLookup& lookup, const char* name, int fallback, int lo, int hi) {
  const char* text = lookup(name);
  if (text == nullptr || *text == '\0') return fallback;
  char* end = nullptr;
  errno = 0;
  const long v = std::strtol(text, &end, 10);
  if (errno != 0 || end == text || *end != '\0' || v < lo || v > hi) {
    throw InputError(std::string("environment variable ") + name + "=\"" + text + "\": expected an integer in [" +
                     std::to_string(lo) + ", " + std::to_string(hi) + "]");
  }
  return static_cast<int>(v);
}

}  // namespace

std::string DistributedEnv::validate() const {
  if (world_size < 1) return "world_size = " + std::to_string(world_size) + ": must be >= 1";
  if (rank < 0 || rank >= world_size) {
    return "rank = " + std::to_string(rank) + ": must be in [0, world_size - 1] = [0, " +
           std::to_string(world_size - 1) + "]";
  }
  if (master_port < 1 || master_port > 65535) {
    return "master_port = " + std::to_string(master_port) + ": must be in [1, 65535]";
  }
  if (world_size > 1 && master_addr.empty()) return "master_addr = \"\": must be given when world_size > 1";
  if (local_rank < 0 || local_rank >= world_size) {
    return "local_rank = " + std::to_string(local_rank) + ": must be in [0, world_size - 1]";
  }
  return "";
}

DistributedEnv parse_distributed_env(const EnvironmentLookup& lookup) {
  DistributedEnv env;
  env.world_size = env_int(lookup, "WORLD_SIZE", 1, 1, 1 << 16);
  env.rank = env_int(lookup, "RANK", 0, 0, env.world_size - 1);
  env.local_rank = env_int(lookup, "LOCAL_RANK", 0, 0, env.world_size - 1);
  if (env.world_size > 1) {
    const char* addr = lookup("MASTER_ADDR");
    if (addr == nullptr || *addr == '\0') {
      throw InputError("WORLD_SIZE=" + std::to_string(env.world_size) + " but MASTER_ADDR is not set");
    }
    if (lookup("MASTER_PORT") == nullptr) {
      throw InputError("WORLD_SIZE=" + std::to_string(env.world_size) + " but MASTER_PORT is not set");
    }
    env.master_addr = addr;
    env.master_port = env_int(lookup, "MASTER_PORT", 29500, 1, 65535);
  }
  return env;
}

}  // namespace covernet::config
