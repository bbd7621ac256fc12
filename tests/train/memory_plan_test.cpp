#include "covernet/train/memory_plan.hpp"

#include <gtest/gtest.h>
#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"
#include "covernet/model/activation_memory.hpp"
#include "covernet/train/loader.hpp"

namespace covernet::train {
namespace {

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); });
}

TEST(AvailableMemory, ReadsMemAvailableAndCgroupLimits) {
  EXPECT_EQ(meminfo_available_bytes("MemTotal:       24000000 kB\nMemFree: 1 kB\nMemAvailable:   21081340 kB\n"),
            21081340.0 * 1024.0);
  EXPECT_FALSE(meminfo_available_bytes("MemTotal: 5 kB\n"));
  EXPECT_EQ(cgroup_headroom_bytes("8000000000\n", "3000000000\n"), 5e9);  // v2 memory.max / memory.current
  EXPECT_FALSE(cgroup_headroom_bytes("max\n", "3000000000\n"));         // v2: no limit
  EXPECT_FALSE(cgroup_headroom_bytes("9223372036854771712\n", "1\n"));   // v1: no limit (page-rounded 2^63)
  EXPECT_EQ(cgroup_headroom_bytes("1000\n", "4000\n"), 0.0);             // over the limit already
  EXPECT_FALSE(cgroup_headroom_bytes("", ""));                           // no such file
  const AvailableMemory host = available_memory(torch::Device(torch::kCPU));
  EXPECT_GT(host.bytes, 0.0);  // Linux has /proc/meminfo
  EXPECT_FALSE(host.source.empty());
}

// 1 GB a sample, 2 GB fixed: a micro-batch of m needs 2 + m GB, of which 85 % of the
// available may be planned.
StepMemory gigabytes() {
  StepMemory s;
  s.per_sample_bytes = 1e9;
  s.fixed_bytes = 2e9;
  return s;
}

TEST(MemoryPlan, KeepsAStepThatFits) {
  const MemoryPlan p = plan_memory(gigabytes(), 12, 2, {20e9, "test"}, config::MemoryFit::kMicroBatches, "b");
  EXPECT_TRUE(p.checked);
  EXPECT_EQ(p.accumulation_steps, 2);
  EXPECT_EQ(p.micro_batch, 6);
  EXPECT_DOUBLE_EQ(p.needed_bytes, 8e9);
  EXPECT_DOUBLE_EQ(p.usable_bytes, 17e9);
  EXPECT_NE(p.summary.find("fits"), std::string::npos);
}

TEST(MemoryPlan, SplitsIntoTheFewestMicroBatchesThatFit) {
  // 10 GB available, 8.5 usable: 12 (14 GB) no, 6 (8 GB) yes.
  MemoryPlan p = plan_memory(gigabytes(), 12, 1, {10e9, "test"}, config::MemoryFit::kMicroBatches, "b");
  EXPECT_EQ(p.accumulation_steps, 2);
  EXPECT_EQ(p.micro_batch, 6);
  EXPECT_NE(p.summary.find("split into micro-batches of 6 (accumulation_steps 2"), std::string::npos) << p.summary;
  // 4 GB, 3.4 usable: only a micro-batch of 1 (3 GB).
  p = plan_memory(gigabytes(), 12, 1, {4e9, "test"}, config::MemoryFit::kMicroBatches, "b");
  EXPECT_EQ(p.accumulation_steps, 12);
  EXPECT_EQ(p.micro_batch, 1);
  // A prime batch has no micro-batches between itself and 1.
  p = plan_memory(gigabytes(), 7, 1, {8e9, "test"}, config::MemoryFit::kMicroBatches, "b");
  EXPECT_EQ(p.accumulation_steps, 7);
}

TEST(MemoryPlan, RefusesWhatCannotFitAndNamesTheBatchAndTheMemory) {
  const std::string what = "batch_size = 64 of 500 x 500 rasters, resnet50 on cpu";
  const std::string e = error_of(
      [&] { plan_memory(gigabytes(), 64, 1, {3e9, "MemAvailable"}, config::MemoryFit::kMicroBatches, what); });
  EXPECT_NE(e.find(what + ": one step needs an estimated 66.0 GB"), std::string::npos) << e;
  EXPECT_NE(e.find("3.00 GB available (MemAvailable)"), std::string::npos) << e;
  EXPECT_NE(e.find("Even micro-batches of 1 sample need 3.00 GB"), std::string::npos) << e;
  // fit_memory refuse: says what would fit instead of doing it.
  const std::string r =
      error_of([&] { plan_memory(gigabytes(), 12, 1, {10e9, "test"}, config::MemoryFit::kRefuse, "b"); });
  EXPECT_NE(r.find("accumulation_steps = 2 (micro-batches of 6, an estimated 8.00 GB) would fit"), std::string::npos)
      << r;
}

TEST(MemoryPlan, OffOrUnknownMemoryIsNotChecked) {
  MemoryPlan p = plan_memory(gigabytes(), 12, 1, {1e9, "test"}, config::MemoryFit::kOff, "b");
  EXPECT_FALSE(p.checked);
  EXPECT_EQ(p.accumulation_steps, 1);
  p = plan_memory(gigabytes(), 12, 1, {}, config::MemoryFit::kMicroBatches, "b");
  EXPECT_FALSE(p.checked);
  EXPECT_NE(p.summary.find("unknown"), std::string::npos);
}

TEST(StepMemory, CountsWeightsOptimiserStateBatchesAndActivations) {
  torch::nn::Linear net(10, 5);  // 55 parameters
  config::TrainConfig c;
  c.model.backbone = config::Backbone::kTiny;
  c.model.input_rows = 32;
  c.model.input_cols = 32;
  c.model.horizon_points = 12;
  c.optimizer = config::Optimizer::kSgd;
  c.momentum = 0.9;
  const torch::Device cpu(torch::kCPU);
  StepMemory s = estimate_step_memory(*net, 7, c, cpu, 8, 4);
  const double sample_input = 4.0 * (3 * 32 * 32 + kStateSize + 2 * 12);
  // weights, gradients, momentum; 4 prefetched + 3 batches of 8 samples.
  EXPECT_DOUBLE_EQ(s.fixed_bytes, 55 * 4.0 * 3 + 7 * 8 * sample_input);
  EXPECT_DOUBLE_EQ(s.per_sample_bytes,
                   model::activation_bytes_per_sample(model::count_activations(config::Backbone::kTiny, 32, 32, 7), 4));
  EXPECT_EQ(s.element_bytes, 4);
  c.optimizer = config::Optimizer::kAdam;  // two moments
  c.mixed_precision = config::MixedPrecision::kBf16;  // + bf16 weight copies; the CPU keeps float32 activations
  s = estimate_step_memory(*net, 7, c, cpu, 8, 4);
  EXPECT_DOUBLE_EQ(s.fixed_bytes, 55 * 4.0 * 4 + 55 * 2.0 + 7 * 8 * sample_input);
  EXPECT_EQ(s.element_bytes, 4);
}

}  // namespace
}  // namespace covernet::train
