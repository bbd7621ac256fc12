#pragma once
// Which machine a result was measured on. Figures from one CPU do not carry to another:
// the mini study's numbers moved by several seed spreads between two machines whose
// only difference was the CPU's oneDNN kernels (README, "The study on real data"), so
// every experiment's results.json says where it ran.

#include <string>
#include <string_view>

namespace covernet::core {

struct MachineInfo {
  std::string cpu;             // the CPU's model name, "unknown" where it cannot be read
  unsigned logical_cores = 0;  // std::thread::hardware_concurrency (0: unknown)
};

// This process's machine (Linux: /proc/cpuinfo).
MachineInfo this_machine();

// The CPU's model name from the text of /proc/cpuinfo: the first "model name" line
// (x86), else the first "Model" line (ARM boards), else "CPU implementer I, part P" (ARM
// servers), trimmed; "unknown" when none holds a value.
std::string cpu_model_from_cpuinfo(std::string_view cpuinfo);

}  // namespace covernet::core
