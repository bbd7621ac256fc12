#pragma once
// Data parallelism over processes with PyTorch's own c10d engine (ProcessGroupGloo; a
// TCPStore at MASTER_ADDR:MASTER_PORT for the rendezvous), configured by the environment
// variables torchrun sets: RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT.

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "covernet/config/distributed_env.hpp"

namespace covernet::train {

using config::DistributedEnv;  // config/distributed_env.hpp: the CLI reads it from the environment

// The collectives the trainer needs. With world_size 1 every call is a no-op.
class Communicator {
 public:
  explicit Communicator(const DistributedEnv& env);
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  const DistributedEnv& env() const { return env_; }
  // In place: each tensor becomes the mean over ranks (one flattened all-reduce, SUM then
  // divided by the world size). All tensors float32, contiguous.
  void allreduce_mean(const std::vector<torch::Tensor>& tensors);
  // In place: each tensor takes rank `root`'s values.
  void broadcast(const std::vector<torch::Tensor>& tensors, int root = 0);
  void barrier();

 private:
  struct Impl;
  DistributedEnv env_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace covernet::train
