#include "covernet/cli/environment.hpp"

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::cli {

config::DistributedEnv distributed_env_from_environment() {
  return config::parse_distributed_env([](const char* name) { return std::getenv(name); });
}

double experiment_follower_wait_s() {
  const char* text = std::getenv("COVERNET_EXPERIMENT_WAIT_S");
  if (text == nullptr || *text == '\0') return 6 * 3600.0;
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (errno != 0 || end == text || *end != '\0' || !std::isfinite(v) || v < 0.0) {
    throw InputError(std::string("environment variable COVERNET_EXPERIMENT_WAIT_S=\"") + text +
                     "\": expected a number of seconds >= 0");
  }
  return v;
}

}  // namespace covernet::cli
