#include "covernet/core/machine.hpp"

#include <gtest/gtest.h>

namespace covernet::core {
namespace {

TEST(Machine, TheCpuModelIsTheFirstModelNameLine) {
  // As /proc/cpuinfo lays out an x86 machine: one block per logical core.
  const char* x86 =
      "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel\t\t: 1\nmodel name\t: AMD EPYC 7B13\n\n"
      "processor\t: 1\nmodel name\t: AMD EPYC 7B13\n";
  EXPECT_EQ(cpu_model_from_cpuinfo(x86), "AMD EPYC 7B13") << "not the numeric 'model' line";
  // An ARM board names its machine under "Model" and has no "model name".
  EXPECT_EQ(cpu_model_from_cpuinfo("processor : 0\nCPU part : 0xd08\n\nModel\t: Raspberry Pi 4 Model B Rev 1.4\n"),
            "Raspberry Pi 4 Model B Rev 1.4");
  EXPECT_EQ(cpu_model_from_cpuinfo("model name\t:   \nmodel name\t: Second\n"), "Second") << "an empty value is skipped";
  EXPECT_EQ(cpu_model_from_cpuinfo("processor\t: 0\nCPU implementer\t: 0x41\nCPU architecture: 8\nCPU part\t: 0xd0c\n"),
            "CPU implementer 0x41, part 0xd0c");
  EXPECT_EQ(cpu_model_from_cpuinfo(""), "unknown");
  EXPECT_EQ(cpu_model_from_cpuinfo("processor : 0\nflags : fpu vme\n"), "unknown");
}

TEST(Machine, ThisMachineIsReadable) {
  const MachineInfo m = this_machine();
  EXPECT_FALSE(m.cpu.empty());
#if defined(__linux__) && defined(__x86_64__)
  EXPECT_NE(m.cpu, "unknown") << "x86 Linux names its CPU in /proc/cpuinfo";
#endif
  EXPECT_GE(m.logical_cores, 1u);
}

}  // namespace
}  // namespace covernet::core
