#pragma once
// Data parallelism over processes with PyTorch's own c10d engine (a TCPStore at
// MASTER_ADDR:MASTER_PORT for the rendezvous), configured by the environment variables
// torchrun sets: RANK, WORLD_SIZE, MASTER_ADDR, MASTER_PORT, LOCAL_RANK. The process group
// is ProcessGroupNCCL when the process trains on CUDA and this libtorch has NCCL (a CMake
// check, src/covernet/train/CMakeLists.txt), ProcessGroupGloo otherwise.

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
  // `device`: where the trainer's model lives (NCCL for CUDA where there is NCCL).
  explicit Communicator(const DistributedEnv& env, const torch::Device& device = torch::Device(torch::kCPU));
  ~Communicator();
  Communicator(const Communicator&) = delete;
  Communicator& operator=(const Communicator&) = delete;

  const DistributedEnv& env() const { return env_; }
  // "nccl", "gloo", or "none" for a world of one.
  const std::string& backend() const { return backend_; }
  // The backend a process group on `device` gets in this build.
  static const char* backend_for(const torch::Device& device);
  // In place: each tensor becomes the mean over ranks (one flattened all-reduce, SUM then
  // divided by the world size). All tensors float32, contiguous.
  void allreduce_mean(const std::vector<torch::Tensor>& tensors);
  // In place: each tensor takes rank `root`'s values.
  void broadcast(const std::vector<torch::Tensor>& tensors, int root = 0);
  void barrier();

 private:
  struct Impl;
  DistributedEnv env_;
  std::string backend_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace covernet::train
