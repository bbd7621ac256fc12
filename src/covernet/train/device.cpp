#include "covernet/train/device.hpp"

#include <ATen/Context.h>
#include <ATen/autocast_mode.h>
#include <torch/version.h>

#include <cmath>

#include "covernet/config/train_config.hpp"
#include "covernet/core/error.hpp"

// libtorch 2.4 made autocast's switches per device type and deprecated the CPU/GPU
// specific ones that 1.13 has.
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 4)
#define COVERNET_AUTOCAST_PER_DEVICE 1
#else
#define COVERNET_AUTOCAST_PER_DEVICE 0
#endif

namespace covernet::train {

namespace {

bool autocast_enabled(bool cuda) {
#if COVERNET_AUTOCAST_PER_DEVICE
  return at::autocast::is_autocast_enabled(cuda ? at::kCUDA : at::kCPU);
#else
  return cuda ? at::autocast::is_enabled() : at::autocast::is_cpu_enabled();
#endif
}

void set_autocast(bool cuda, bool enabled) {
#if COVERNET_AUTOCAST_PER_DEVICE
  at::autocast::set_autocast_enabled(cuda ? at::kCUDA : at::kCPU, enabled);
#else
  cuda ? at::autocast::set_enabled(enabled) : at::autocast::set_cpu_enabled(enabled);
#endif
}

at::ScalarType autocast_dtype(bool cuda) {
#if COVERNET_AUTOCAST_PER_DEVICE
  return at::autocast::get_autocast_dtype(cuda ? at::kCUDA : at::kCPU);
#else
  return cuda ? at::autocast::get_autocast_gpu_dtype() : at::autocast::get_autocast_cpu_dtype();
#endif
}

void set_autocast_dtype(bool cuda, at::ScalarType dtype) {
#if COVERNET_AUTOCAST_PER_DEVICE
  at::autocast::set_autocast_dtype(cuda ? at::kCUDA : at::kCPU, dtype);
#else
  cuda ? at::autocast::set_autocast_gpu_dtype(dtype) : at::autocast::set_autocast_cpu_dtype(dtype);
#endif
}

}  // namespace

torch::Device resolve_device(const std::string& name, const std::string& field, int local_rank) {
  if (!config::valid_device_name(name)) {
    throw InputError(field + " = '" + name + "': must be auto, cpu, cuda or cuda:N");
  }
  const bool has_cuda = torch::cuda::is_available();
  if (name == "cpu" || (name == "auto" && !has_cuda)) return torch::Device(torch::kCPU);
  const int index = name.size() > 5 ? std::stoi(name.substr(5)) : local_rank;
  const int seen = has_cuda ? static_cast<int>(torch::cuda::device_count()) : 0;
  if (index >= seen) {
    throw InputError(field + " = '" + name + "': this process sees " + std::to_string(seen) + " CUDA device" +
                     (seen == 1 ? "" : "s") +
                     (has_cuda ? "" : " (this libtorch has no CUDA, or no GPU is visible; Debian's libtorch is a CPU "
                                      "build: see the README's GPU section, or use device cpu)"));
  }
  return torch::Device(torch::kCUDA, static_cast<c10::DeviceIndex>(index));
}

void check_speed_options(config::MixedPrecision precision, const torch::Device& device) {
  if (precision == config::MixedPrecision::kFp16 && !device.is_cuda()) {
    throw InputError("mixed_precision = fp16: needs a CUDA device (libtorch's CPU autocast is bf16 only); use bf16 "
                     "on the CPU");
  }
}

AutocastScope::AutocastScope(const torch::Device& device, config::MixedPrecision precision) {
  if (precision == config::MixedPrecision::kNone) return;
  active_ = true;
  cuda_ = device.is_cuda();
  was_enabled_ = autocast_enabled(cuda_);
  previous_dtype_ = autocast_dtype(cuda_);
  set_autocast(cuda_, true);
  set_autocast_dtype(cuda_, precision == config::MixedPrecision::kFp16 ? at::kHalf : at::kBFloat16);
  at::autocast::increment_nesting();
}

AutocastScope::~AutocastScope() {
  if (!active_) return;
  // As torch.autocast's __exit__: the cast weights cached for this scope are freed when
  // the outermost scope closes.
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  set_autocast(cuda_, was_enabled_);
  set_autocast_dtype(cuda_, previous_dtype_);
}

LossScaler::LossScaler(double initial_scale, int growth_interval, double growth, double backoff)
    : scale_(initial_scale), growth_interval_(growth_interval), growth_(growth), backoff_(backoff) {
  if (!(initial_scale > 0.0) || growth_interval < 1 || !(growth > 1.0) || !(backoff > 0.0 && backoff < 1.0)) {
    throw std::invalid_argument("LossScaler: scale > 0, growth_interval >= 1, growth > 1, 0 < backoff < 1");
  }
}

bool LossScaler::unscale(const std::vector<torch::Tensor>& parameters) const {
  torch::NoGradGuard no_grad;
  bool finite = true;
  for (const auto& p : parameters) {
    torch::Tensor g = p.grad();
    if (!g.defined()) continue;
    g.div_(scale_);
    if (finite && !torch::isfinite(g).all().item<bool>()) finite = false;
  }
  return finite;
}

void LossScaler::update(bool finite) {
  if (!finite) {
    scale_ *= backoff_;
    good_steps_ = 0;
    return;
  }
  if (++good_steps_ >= growth_interval_) {
    scale_ *= growth_;
    good_steps_ = 0;
  }
}

void to_channels_last(torch::nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& p : module.parameters()) {
    if (p.dim() == 4) p.set_data(p.contiguous(torch::MemoryFormat::ChannelsLast));
  }
  for (auto& b : module.buffers()) {
    if (b.dim() == 4) b.set_data(b.contiguous(torch::MemoryFormat::ChannelsLast));
  }
}

void set_cudnn_benchmark(bool on) { at::globalContext().setBenchmarkCuDNN(on); }

void move_optimizer_state(torch::optim::Optimizer& optimizer, const torch::Device& device) {
  for (auto& [key, state] : optimizer.state()) {
    if (auto* sgd = dynamic_cast<torch::optim::SGDParamState*>(state.get())) {
      if (sgd->momentum_buffer().defined()) sgd->momentum_buffer(sgd->momentum_buffer().to(device));
    } else if (auto* adam = dynamic_cast<torch::optim::AdamParamState*>(state.get())) {
      if (adam->exp_avg().defined()) adam->exp_avg(adam->exp_avg().to(device));
      if (adam->exp_avg_sq().defined()) adam->exp_avg_sq(adam->exp_avg_sq().to(device));
      if (adam->max_exp_avg_sq().defined()) adam->max_exp_avg_sq(adam->max_exp_avg_sq().to(device));
    } else {
      throw std::logic_error("move_optimizer_state: an optimiser state other than SGD's or Adam's");
    }
  }
}

torch::Tensor to_device(const torch::Tensor& t, const torch::Device& device) {
  if (t.device() == device) return t;
  if (device.is_cuda() && t.device().is_cpu()) return t.pin_memory().to(device, /*non_blocking=*/true);
  return t.to(device);
}

torch::Device device_of(const torch::nn::Module& module) {
  const auto params = module.parameters();
  return params.empty() ? torch::Device(torch::kCPU) : params.front().device();
}

}  // namespace covernet::train
