#include "covernet/core/machine.hpp"

#include <fstream>
#include <sstream>
#include <thread>

namespace covernet::core {

namespace {

std::string_view trimmed(std::string_view s) {
  const auto first = s.find_first_not_of(" \t\r");
  if (first == std::string_view::npos) return {};
  return s.substr(first, s.find_last_not_of(" \t\r") - first + 1);
}

// The value of the first "KEY : value" line whose key is `key`, empty when none.
std::string_view value_of(std::string_view text, std::string_view key) {
  while (!text.empty()) {
    const auto end = text.find('\n');
    const std::string_view line = text.substr(0, end);
    text = end == std::string_view::npos ? std::string_view{} : text.substr(end + 1);
    const auto colon = line.find(':');
    if (colon != std::string_view::npos && trimmed(line.substr(0, colon)) == key) {
      if (const std::string_view v = trimmed(line.substr(colon + 1)); !v.empty()) return v;
    }
  }
  return {};
}

}  // namespace

std::string cpu_model_from_cpuinfo(std::string_view cpuinfo) {
  for (std::string_view key : {"model name", "Model"}) {
    if (const std::string_view v = value_of(cpuinfo, key); !v.empty()) return std::string(v);
  }
  // ARM servers name neither: the core's implementer and part numbers (0x41 is Arm Ltd).
  const std::string_view implementer = value_of(cpuinfo, "CPU implementer"), part = value_of(cpuinfo, "CPU part");
  if (!implementer.empty() && !part.empty()) {
    return "CPU implementer " + std::string(implementer) + ", part " + std::string(part);
  }
  return "unknown";
}

MachineInfo this_machine() {
  MachineInfo m;
  std::ifstream in("/proc/cpuinfo");
  std::ostringstream text;
  if (in) text << in.rdbuf();
  m.cpu = cpu_model_from_cpuinfo(text.str());
  m.logical_cores = std::thread::hardware_concurrency();
  return m;
}

}  // namespace covernet::core
