#include "covernet/train/distributed.hpp"

#include <map>

#include <torch/version.h>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef COVERNET_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include "covernet/core/error.hpp"

namespace covernet::train {

namespace {

// Flattens `tensors` into one contiguous buffer on `device` and back (one collective
// per call; NCCL needs every tensor of it on the process's GPU, and the trainer's loss
// is on the CPU).
torch::Tensor flatten(const std::vector<torch::Tensor>& tensors, const torch::Device& device) {
  std::vector<torch::Tensor> flat;
  flat.reserve(tensors.size());
  for (const auto& t : tensors) flat.push_back(t.reshape({-1}).to(device));
  return torch::cat(flat);
}

void unflatten(const torch::Tensor& buffer, const std::vector<torch::Tensor>& tensors) {
  std::int64_t at = 0;
  for (const auto& t : tensors) {
    const std::int64_t n = t.numel();
    t.copy_(buffer.slice(0, at, at + n).view(t.sizes()));
    at += n;
  }
}

}  // namespace

// The process group's common interface: c10d::ProcessGroup in libtorch 1.x, where
// ProcessGroupGloo and ProcessGroupNCCL derive from it; c10d::Backend since 2.0, where
// they derive from that instead (the collectives below have the same signatures).
#if TORCH_VERSION_MAJOR >= 2
using GroupBase = c10d::Backend;
#else
using GroupBase = c10d::ProcessGroup;
#endif

struct Communicator::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<GroupBase> group;
  torch::Device device{torch::kCPU};  // where the collectives' buffers live
};

const char* Communicator::backend_for(const torch::Device& device) {
#ifdef COVERNET_WITH_NCCL
  if (device.is_cuda()) return "nccl";
#else
  (void)device;
#endif
  return "gloo";
}

Communicator::Communicator(const DistributedEnv& env, const torch::Device& device)
    : env_(env), backend_(env.world_size > 1 ? backend_for(device) : "none") {
  if (env_.world_size <= 1) return;
  impl_ = std::make_unique<Impl>();
  c10d::TCPStoreOptions store_options;
  store_options.port = static_cast<std::uint16_t>(env_.master_port);
  store_options.isServer = env_.rank == 0;
  store_options.numWorkers = static_cast<std::size_t>(env_.world_size);
  store_options.timeout = std::chrono::seconds(300);
  impl_->store = c10::make_intrusive<c10d::TCPStore>(env_.master_addr, store_options);
#ifdef COVERNET_WITH_NCCL
  if (backend_ == "nccl") {
    impl_->device = device;
    impl_->group = c10::make_intrusive<c10d::ProcessGroupNCCL>(impl_->store, env_.rank, env_.world_size,
                                                               c10d::ProcessGroupNCCL::Options::create());
    return;
  }
#endif
  auto options = c10d::ProcessGroupGloo::Options::create(std::chrono::minutes(30));
  const bool loopback = env_.master_addr == "127.0.0.1" || env_.master_addr == "localhost";
  // On one machine: the loopback interface. Across machines: the interface this host's
  // own name resolves to (as torch.distributed does by default).
  options->devices.push_back(loopback ? c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1")
                                      : c10d::ProcessGroupGloo::createDefaultDevice());
  impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, env_.rank, env_.world_size, options);
}

Communicator::~Communicator() = default;

void Communicator::allreduce_mean(const std::vector<torch::Tensor>& tensors) {
  if (!impl_ || tensors.empty()) return;
  std::vector<torch::Tensor> buffer{flatten(tensors, impl_->device)};
  impl_->group->allreduce(buffer)->wait();
  buffer[0].div_(static_cast<double>(env_.world_size));
  unflatten(buffer[0], tensors);
}

void Communicator::broadcast(const std::vector<torch::Tensor>& tensors, int root) {
  if (!impl_ || tensors.empty()) return;
  // One collective per dtype (BatchNorm's num_batches_tracked is int64).
  std::map<c10::ScalarType, std::vector<torch::Tensor>> by_type;
  for (const auto& t : tensors) by_type[t.scalar_type()].push_back(t);
  for (auto& [type, group] : by_type) {
    std::vector<torch::Tensor> buffer{flatten(group, impl_->device)};
    c10d::BroadcastOptions options;
    options.rootRank = root;
    impl_->group->broadcast(buffer, options)->wait();
    unflatten(buffer[0], group);
  }
}

void Communicator::barrier() {
  if (!impl_) return;
  impl_->group->barrier()->wait();
}

}  // namespace covernet::train
