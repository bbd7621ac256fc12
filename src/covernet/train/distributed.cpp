#include "covernet/train/distributed.hpp"

#include <map>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "covernet/core/error.hpp"

namespace covernet::train {

namespace {

// Flattens `tensors` into one contiguous buffer and back (one collective per call).
torch::Tensor flatten(const std::vector<torch::Tensor>& tensors) {
  std::vector<torch::Tensor> flat;
  flat.reserve(tensors.size());
  for (const auto& t : tensors) flat.push_back(t.reshape({-1}));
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

struct Communicator::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

Communicator::Communicator(const DistributedEnv& env) : env_(env) {
  if (env_.world_size <= 1) return;
  impl_ = std::make_unique<Impl>();
  c10d::TCPStoreOptions store_options;
  store_options.port = static_cast<std::uint16_t>(env_.master_port);
  store_options.isServer = env_.rank == 0;
  store_options.numWorkers = static_cast<std::size_t>(env_.world_size);
  store_options.timeout = std::chrono::seconds(300);
  impl_->store = c10::make_intrusive<c10d::TCPStore>(env_.master_addr, store_options);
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
  std::vector<torch::Tensor> buffer{flatten(tensors)};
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
    std::vector<torch::Tensor> buffer{flatten(group)};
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
