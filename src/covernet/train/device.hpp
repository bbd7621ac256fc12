#pragma once
// Where a training or a prediction runs, and the speed options of a step
// (docs/training.md "Devices and speed"): the device, mixed precision (bf16 autocast, or
// fp16 autocast with a dynamic loss scale), channels_last, cuDNN benchmark mode, and
// moving optimiser state between devices (a checkpoint written on a GPU resumes on a
// CPU and the other way round).
//
// The libtorch API differences between Debian's 1.13 and 2.x (autocast's per-device
// functions) are behind version checks in device.cpp only.

#include <string>

#include <torch/torch.h>

#include "covernet/config/kinds.hpp"

namespace covernet::train {

// The device a config's `device` names: "auto" is CUDA device `local_rank` (LOCAL_RANK:
// one process per GPU) when this libtorch has CUDA and sees a GPU, else the CPU; "cuda"
// is CUDA device `local_rank`. InputError naming `field` when the name is not one of
// auto, cpu, cuda, cuda:N, or names a CUDA device this process does not see (with how
// many it sees, and whether this libtorch was built with CUDA at all).
torch::Device resolve_device(const std::string& name, const std::string& field = "device", int local_rank = 0);

// What a config's speed options mean on `device`; InputError for combinations that
// cannot work: fp16 on the CPU (libtorch's CPU autocast is bf16 only), and
// cudnn_benchmark on the CPU is accepted and ignored (documented).
void check_speed_options(config::MixedPrecision precision, const torch::Device& device);

// Autocast for the forward pass and the loss, as torch.autocast(device_type, dtype)
// does: on while the object lives, the previous state restored after. Nothing for
// MixedPrecision::kNone.
class AutocastScope {
 public:
  AutocastScope(const torch::Device& device, config::MixedPrecision precision);
  ~AutocastScope();
  AutocastScope(const AutocastScope&) = delete;
  AutocastScope& operator=(const AutocastScope&) = delete;

 private:
  bool active_ = false, cuda_ = false, was_enabled_ = false;
  at::ScalarType previous_dtype_ = at::kFloat;
};

// The dynamic loss scale of fp16 training (torch.cuda.amp.GradScaler's rules): the loss
// is multiplied by scale() before backward; unscale() divides the gradients back and
// says whether they are all finite; a step with non-finite gradients is skipped and the
// scale halved, and after growth_interval finite steps in a row the scale doubles.
// Plain tensor arithmetic, so it runs (and is tested) on any device.
class LossScaler {
 public:
  explicit LossScaler(double initial_scale = 65536.0, int growth_interval = 2000, double growth = 2.0,
                      double backoff = 0.5);
  double scale() const { return scale_; }
  // Divides every defined gradient by scale(); true when all of them are finite.
  bool unscale(const std::vector<torch::Tensor>& parameters) const;
  // After a step: `finite` as unscale() said.
  void update(bool finite);

 private:
  double scale_;
  int growth_interval_, good_steps_ = 0;
  double growth_, backoff_;
};

// Conv weights (4-d parameters) and 4-d buffers in channels_last memory format.
void to_channels_last(torch::nn::Module& module);

// cuDNN's benchmark mode (a no-op without CUDA).
void set_cudnn_benchmark(bool on);

// Every tensor of the optimiser's state (SGD momentum, Adam moments) moved to `device`:
// after a checkpoint's state was read onto the CPU and the model moved to the device.
void move_optimizer_state(torch::optim::Optimizer& optimizer, const torch::Device& device);

// `t` on `device`: the same tensor on the CPU; for CUDA copied through pinned host
// memory, non-blocking (the copy overlaps the work queued before it).
torch::Tensor to_device(const torch::Tensor& t, const torch::Device& device);

// The device of a module's first parameter (the CPU for a module without parameters).
torch::Device device_of(const torch::nn::Module& module);

}  // namespace covernet::train
