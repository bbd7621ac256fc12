#pragma once
// Whether one training step fits the memory of its device, before it is taken
// (docs/training.md "Memory"). A step's memory is the activations autograd keeps
// (model/activation_memory.hpp, per sample of a micro-batch) plus what does not grow with
// the batch (weights, gradients, optimiser state, autocast's weight copies, the loader's
// batches in flight). When a micro-batch of the configured size does not fit, the batch
// is split into more micro-batches (gradient accumulation: the same step, BatchNorm
// aside), or, where even micro-batches of one sample do not fit, training is refused
// with a message naming the batch, the raster and the memory, instead of being killed
// by the kernel half-way through its first step.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include <torch/torch.h>

#include "covernet/config/train_config.hpp"

namespace covernet::train {

// What a device has free; bytes 0 when it cannot be told.
struct AvailableMemory {
  double bytes = 0.0;
  std::string source;  // "MemAvailable", "cgroup memory limit", "memory_limit_gb"
};

// /proc/meminfo's MemAvailable in bytes (nullopt when the text has none).
std::optional<double> meminfo_available_bytes(std::string_view meminfo);
// A cgroup's limit minus its usage, from the texts of memory.max / memory.limit_in_bytes
// and memory.current / memory.usage_in_bytes; nullopt for no limit ("max", or v1's
// page-rounded 2^63).
std::optional<double> cgroup_headroom_bytes(std::string_view limit, std::string_view usage);
// The host's: the smaller of MemAvailable and the process's cgroup headroom (the kernel
// kills a container at its cgroup limit however much the machine has free).
AvailableMemory available_host_memory();
// The device's: the host's for the CPU; unknown (bytes 0) for CUDA, where the step is
// checked against memory_limit_gb only (not yet cudaMemGetInfo).
AvailableMemory available_memory(const torch::Device& device);

// One step's estimate on `device` for `net` under `config`, per rank.
struct StepMemory {
  double per_sample_bytes = 0.0;  // activations of one sample
  double fixed_bytes = 0.0;       // weights, gradients, optimiser state, loader buffers
  int element_bytes = 4;          // of the activations: 2 where CUDA autocast keeps bf16/fp16
  double needed(int micro_batch) const { return fixed_bytes + per_sample_bytes * micro_batch; }
};
StepMemory estimate_step_memory(const torch::nn::Module& net, std::int64_t head_outputs, const config::TrainConfig& config,
                                const torch::Device& device, int rank_batch, int prefetch_batches);

// The fraction of the available memory a step may plan to use: the rest is for the
// process's other allocations (the rasterizer's maps, the loader's threads, the C++
// runtime) and the allocator's fragmentation.
inline constexpr double kUsableFraction = 0.85;

struct MemoryPlan {
  int accumulation_steps = 1;  // what the run uses (>= the config's)
  int micro_batch = 1;
  double needed_bytes = 0.0;   // the estimate at that micro-batch
  double usable_bytes = 0.0;   // kUsableFraction of the available (0: unknown, not checked)
  std::string source;
  bool checked = false;        // false: fit_memory off, or the available memory unknown
  // One line for the log: the estimate, the memory, and what was decided.
  std::string summary;
};

// The plan for a rank's batch of `rank_batch` at the config's accumulation_steps:
// unchanged when it fits (or is not checked); with fit_memory micro_batches the smallest
// accumulation_steps dividing rank_batch whose micro-batch fits; InputError when none
// does, or when one would but fit_memory is refuse. `what` names the step in messages
// ("batch_size = 64 of 500 x 500 rasters, resnet50").
MemoryPlan plan_memory(const StepMemory& step, int rank_batch, int accumulation_steps, const AvailableMemory& available,
                       config::MemoryFit fit, const std::string& what);

}  // namespace covernet::train
