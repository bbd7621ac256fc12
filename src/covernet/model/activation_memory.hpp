#pragma once
// How much memory one training step's activations take, per sample, from the model's
// architecture (docs/training.md "Memory"): what autograd keeps from the forward pass
// for the backward pass, counted layer by layer as backbone.cpp builds the network.
//
// Why an estimate from the architecture and not a measurement: a trial step at the
// configured batch is exactly what gets a process killed by the kernel (the paper's
// ResNet-50, 500 x 500, batch 64 needs about 28 GB); the count is deterministic, costs
// nothing, and is checked against libtorch's own allocations in the tests.
//
// What is counted, per sample (PyTorch's autograd rules for these ops):
//   - the normalised image (the first convolution's input);
//   - every convolution's output (BatchNorm keeps its input for backward);
//   - every ReLU's output (ReLU keeps its result; the next convolution keeps its input);
//   - the max-pool's int64 indices;
//   - the head: features + state, fc1, its ReLU, the outputs (small next to the rest);
//   - the backward's transient gradients: 1.5 times the largest single activation.
// Not counted: weights, gradients and optimiser state (per model, not per sample: see
// train/memory_plan.hpp), and allocator fragmentation.

#include <cstdint>

#include "covernet/config/model_config.hpp"

namespace covernet::model {

struct ActivationCount {
  double saved_elements = 0.0;    // per sample, in the activations' dtype
  double index_bytes = 0.0;       // per sample: max-pool indices (int64)
  double largest_elements = 0.0;  // per sample: the largest single activation tensor
};

// The backbone's count at rows x cols, plus a head with `head_outputs` outputs (fc2's
// width: the set size, or MTP's modes x (2T + 1)).
ActivationCount count_activations(config::Backbone backbone, int rows, int cols, std::int64_t head_outputs);

// Bytes per sample of one training step's activations: saved and transient elements at
// `element_bytes` each (4 for float32; 2 where autocast keeps activations in bf16/fp16)
// plus the indices.
double activation_bytes_per_sample(const ActivationCount& count, int element_bytes);

}  // namespace covernet::model
