#include "covernet/train/memory_plan.hpp"

#include <charconv>
#include <cmath>
#include <fstream>
#include <sstream>

#include "covernet/core/error.hpp"
#include "covernet/model/activation_memory.hpp"
#include "covernet/train/loader.hpp"


namespace covernet::train {

namespace {

std::optional<double> leading_number(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  unsigned long long value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end == text.data()) return std::nullopt;
  return static_cast<double>(value);
}

std::string read_small_file(const char* path) {
  std::ifstream in(path);
  if (!in) return "";
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

std::string gb(double bytes) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(bytes < 10e9 ? 2 : 1);
  os << bytes / 1e9 << " GB";
  return os.str();
}

}  // namespace

std::optional<double> meminfo_available_bytes(std::string_view meminfo) {
  constexpr std::string_view key = "MemAvailable:";
  const std::size_t at = meminfo.find(key);
  if (at == std::string_view::npos) return std::nullopt;
  const std::optional<double> kb = leading_number(meminfo.substr(at + key.size()));
  if (!kb) return std::nullopt;
  return *kb * 1024.0;
}

std::optional<double> cgroup_headroom_bytes(std::string_view limit, std::string_view usage) {
  const std::optional<double> max = leading_number(limit), used = leading_number(usage);
  // v2 writes "max" for no limit, v1 a page-rounded 2^63 - 1.
  if (!max || *max >= 0x1p60) return std::nullopt;
  return std::max(0.0, *max - used.value_or(0.0));
}

AvailableMemory available_host_memory() {
  AvailableMemory out;
  if (const auto free = meminfo_available_bytes(read_small_file("/proc/meminfo"))) out = {*free, "MemAvailable"};
  for (const auto& [limit, usage] : {std::pair{"/sys/fs/cgroup/memory.max", "/sys/fs/cgroup/memory.current"},
                                     std::pair{"/sys/fs/cgroup/memory/memory.limit_in_bytes",
                                               "/sys/fs/cgroup/memory/memory.usage_in_bytes"}}) {
    const auto headroom = cgroup_headroom_bytes(read_small_file(limit), read_small_file(usage));
    if (headroom && (out.bytes == 0.0 || *headroom < out.bytes)) out = {*headroom, "cgroup memory limit"};
  }
  return out;
}

AvailableMemory available_memory(const torch::Device& device) {
  // CUDA's free memory (cudaMemGetInfo) needs the CUDA runtime on the link line, which
  // only a CUDA libtorch build has; until that build is tested, a GPU step is checked
  // against memory_limit_gb only.
  if (device.is_cpu()) return available_host_memory();
  return {};
}

StepMemory estimate_step_memory(const torch::nn::Module& net, std::int64_t head_outputs, const config::TrainConfig& config,
                                const torch::Device& device, int rank_batch, int prefetch_batches) {
  StepMemory step;
  // CUDA autocast keeps activations in the low-precision dtype; libtorch's CPU autocast
  // casts back to float32 around most ops, so the CPU is counted at 4 bytes.
  step.element_bytes = device.is_cuda() && config.mixed_precision != config::MixedPrecision::kNone ? 2 : 4;
  step.per_sample_bytes = model::activation_bytes_per_sample(
      model::count_activations(config.model.backbone, config.model.input_rows, config.model.input_cols, head_outputs),
      step.element_bytes);
  double parameters = 0.0;
  for (const auto& p : net.parameters()) parameters += static_cast<double>(p.numel());
  // Weights and gradients, the optimiser's per-parameter state (SGD momentum: one
  // buffer; Adam: two moments), autocast's low-precision weight copies.
  double copies = 2.0;
  if (config.optimizer == config::Optimizer::kAdam) copies += 2.0;
  else if (config.momentum > 0.0) copies += 1.0;
  step.fixed_bytes = parameters * 4.0 * copies;
  if (config.mixed_precision != config::MixedPrecision::kNone) step.fixed_bytes += parameters * 2.0;
  // The batch on the device, and on the CPU the loader's batches in flight as well
  // (prefetch_batches ahead, the one being consumed, the one being filled).
  const double sample_input = 4.0 * (3.0 * config.model.input_rows * config.model.input_cols + kStateSize +
                                     2.0 * config.model.horizon_points);
  const double batches = device.is_cpu() ? prefetch_batches + 3.0 : 1.0;
  step.fixed_bytes += batches * rank_batch * sample_input;
  if (device.is_cuda()) step.fixed_bytes += 0.5e9;  // the CUDA context, cuDNN's workspaces
  return step;
}

MemoryPlan plan_memory(const StepMemory& step, int rank_batch, int accumulation_steps, const AvailableMemory& available,
                       config::MemoryFit fit, const std::string& what) {
  MemoryPlan plan;
  plan.accumulation_steps = accumulation_steps;
  plan.micro_batch = rank_batch / accumulation_steps;
  plan.needed_bytes = step.needed(plan.micro_batch);
  plan.source = available.source;
  const std::string estimate = "one step needs an estimated " + gb(plan.needed_bytes) + " (" +
                               gb(step.per_sample_bytes) + " a sample x " + std::to_string(plan.micro_batch) + ", " +
                               gb(step.fixed_bytes) + " for weights, gradients, optimiser state and batches)";
  if (fit == config::MemoryFit::kOff || available.bytes <= 0.0) {
    plan.summary = estimate + "; " +
                   (fit == config::MemoryFit::kOff ? "not checked (fit_memory off)"
                                                   : "not checked (the device's free memory is unknown)");
    return plan;
  }
  plan.checked = true;
  plan.usable_bytes = kUsableFraction * available.bytes;
  const std::string memory = gb(available.bytes) + " available (" + available.source + "), " + gb(plan.usable_bytes) +
                             " usable";
  if (plan.needed_bytes <= plan.usable_bytes) {
    plan.summary = estimate + "; " + memory + ": fits";
    return plan;
  }
  for (int steps = accumulation_steps + 1; steps <= rank_batch; ++steps) {
    if (rank_batch % steps != 0 || step.needed(rank_batch / steps) > plan.usable_bytes) continue;
    const int micro = rank_batch / steps;
    if (fit == config::MemoryFit::kRefuse) {
      throw InputError(what + ": " + estimate + "; " + memory + ". accumulation_steps = " + std::to_string(steps) +
                       " (micro-batches of " + std::to_string(micro) +
                       ", an estimated " + gb(step.needed(micro)) + ") would fit: set it, or fit_memory micro_batches");
    }
    plan.summary = estimate + "; " + memory + ": split into micro-batches of " + std::to_string(micro) +
                   " (accumulation_steps " + std::to_string(steps) + ", an estimated " + gb(step.needed(micro)) + ")";
    plan.accumulation_steps = steps;
    plan.micro_batch = micro;
    plan.needed_bytes = step.needed(micro);
    return plan;
  }
  throw InputError(what + ": " + estimate + "; " + memory + ". Even micro-batches of 1 sample need " +
                   gb(step.needed(1)) +
                   ": use a smaller raster or backbone, or more ranks; memory_limit_gb or fit_memory off override "
                   "the check");
}

}  // namespace covernet::train
