#include "covernet/model/activation_memory.hpp"

#include <gtest/gtest.h>

#include <iostream>

#include <torch/torch.h>

#include "covernet/model/allocation_counter.hpp"
#include "covernet/model/backbone.hpp"
#include "covernet/model/models.hpp"

namespace covernet::model {
namespace {

using config::Backbone;

// The head's share, per sample: cat(features, state), fc1 and its ReLU, fc2's outputs
// and the softmax (activation_memory.hpp).
double head_elements(double features, double outputs) {
  return features + static_cast<double>(kStateDim) + 2.0 * static_cast<double>(kHiddenUnits) + 2.0 * outputs;
}

TEST(ActivationMemory, TinyBackboneCountedByHand) {
  // 8 x 8 input: image 3*64 = 192; three stride-2 stages to 4x4, 2x2, 1x1 with 16, 32,
  // 64 channels, each a conv output and a ReLU output: 2*16*16 + 2*32*4 + 2*64*1.
  const ActivationCount c = count_activations(Backbone::kTiny, 8, 8, 10);
  EXPECT_DOUBLE_EQ(c.saved_elements, 192.0 + 512.0 + 256.0 + 128.0 + head_elements(64, 10));
  EXPECT_DOUBLE_EQ(c.largest_elements, 256.0);
  EXPECT_DOUBLE_EQ(c.index_bytes, 0.0);
  EXPECT_DOUBLE_EQ(activation_bytes_per_sample(c, 4), 4.0 * (c.saved_elements + 1.5 * 256.0));
  EXPECT_DOUBLE_EQ(activation_bytes_per_sample(c, 2), 2.0 * (c.saved_elements + 1.5 * 256.0));
}

TEST(ActivationMemory, ResNet18CountedByHandAt64Pixels) {
  // conv1 (stride 2) 32x32, max-pool 16x16, then layers at 16, 8, 4, 2 pixels a side.
  // Each BasicBlock keeps conv1, relu, conv2 and the final relu (4 tensors of planes x
  // side^2), plus the downsample conv in the first block of layers 2-4.
  const double image = 3 * 64 * 64;
  const double stem = 2 * 64 * 32 * 32 + 64 * 16 * 16;  // conv1, relu, max-pool output
  const double layer1 = 2 * 4 * 64 * 256.0;
  const double layer2 = 2 * 4 * 128 * 64.0 + 128 * 64;
  const double layer3 = 2 * 4 * 256 * 16.0 + 256 * 16;
  const double layer4 = 2 * 4 * 512 * 4.0 + 512 * 4;
  const ActivationCount c = count_activations(Backbone::kResNet18, 64, 64, 0);
  EXPECT_DOUBLE_EQ(c.saved_elements, image + stem + layer1 + layer2 + layer3 + layer4 + head_elements(512, 0));
  EXPECT_DOUBLE_EQ(c.largest_elements, 64 * 32 * 32);
  EXPECT_DOUBLE_EQ(c.index_bytes, 8.0 * 64 * 16 * 16);
}

TEST(ActivationMemory, ThePapersResNet50StepDoesNotFitThisMachine) {
  // The paper's setting: ResNet-50, 500 x 500, batch 64, which was killed by the kernel
  // on this 24 GB machine at 23.5 GB resident. Counted by hand from the layer shapes
  // (250, 125, 63, 32, 16 pixels a side): about 108 M float32 values a sample kept,
  // 432 MB, plus 1.5 x the largest (64 x 250 x 250) for the backward's gradients, 24 MB.
  const double per_sample = activation_bytes_per_sample(count_activations(Backbone::kResNet50, 500, 500, 2000), 4);
  EXPECT_GT(per_sample, 440e6);
  EXPECT_LT(per_sample, 480e6);
  EXPECT_GT(64 * per_sample, 24e9);
  // The count grows with the pixels (up to the rounding of odd sides).
  const double at_250 = activation_bytes_per_sample(count_activations(Backbone::kResNet50, 250, 250, 2000), 4);
  EXPECT_NEAR(per_sample / at_250, 4.0, 0.1);
}

// What libtorch really allocates in one forward and backward pass of a backbone in
// training mode, beyond the parameters' gradients (which the backward allocates, and
// memory_plan counts per model): the estimate must be close, and must not be below it
// by much (an estimate that undercounts lets a run be killed).
double measured_over_estimate(Backbone backbone, int rows, int cols, int batch) {
  torch::manual_seed(0);
  auto net = make_backbone(backbone);
  net->train();
  std::int64_t gradient_bytes = 0;
  for (const auto& p : net->parameters()) gradient_bytes += p.numel() * static_cast<std::int64_t>(sizeof(float));
  const torch::Tensor images = torch::rand({batch, 3, rows, cols});
  std::int64_t peak = 0;
  {
    CpuAllocationCounter counter;
    net->forward(images).sum().backward();
    peak = counter.peak_bytes();
  }
  const double estimate = batch * activation_bytes_per_sample(count_activations(backbone, rows, cols, 0), 4);
  return static_cast<double>(peak - gradient_bytes) / estimate;
}

TEST(ActivationMemory, EstimateIsCloseToWhatLibtorchAllocates) {
  for (const auto& [backbone, side, batch] :
       {std::tuple{Backbone::kTiny, 96, 8}, std::tuple{Backbone::kResNet18, 128, 4},
        std::tuple{Backbone::kResNet50, 96, 2}}) {
    const double ratio = measured_over_estimate(backbone, side, side, batch);
    std::cout << config::name(backbone) << " at " << side << " px, batch " << batch
              << ": allocated / estimated = " << ratio << "\n";
    SCOPED_TRACE(std::string(config::name(backbone)) + " at " + std::to_string(side) + " px, batch " +
                 std::to_string(batch));
    EXPECT_GT(ratio, 0.6) << "measured / estimated = " << ratio;
    EXPECT_LT(ratio, 1.1) << "measured / estimated = " << ratio;
  }
}

TEST(ActivationMemory, CounterSeesAllocationsAndFrees) {
  CpuAllocationCounter counter;
  {
    const torch::Tensor t = torch::empty({1000}, torch::kFloat32);
    EXPECT_GE(counter.live_bytes(), 4000);
  }
  EXPECT_EQ(counter.live_bytes(), 0);
  EXPECT_GE(counter.peak_bytes(), 4000);
  counter.reset_peak();
  EXPECT_EQ(counter.peak_bytes(), 0);
}

}  // namespace
}  // namespace covernet::model
