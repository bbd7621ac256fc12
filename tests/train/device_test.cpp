#include "covernet/train/device.hpp"

#include <gtest/gtest.h>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"

namespace covernet::train {
namespace {

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); });
}

TEST(ResolveDevice, CpuAutoAndWhatThisProcessSees) {
  EXPECT_EQ(resolve_device("cpu"), torch::Device(torch::kCPU));
  if (torch::cuda::is_available()) {
    EXPECT_EQ(resolve_device("auto"), torch::Device(torch::kCUDA, 0));
  } else {
    // Debian's CPU libtorch (CI): auto falls back to the CPU, cuda is refused and says why.
    EXPECT_EQ(resolve_device("auto"), torch::Device(torch::kCPU));
    const std::string e = error_of([] { resolve_device("cuda:1", "training.device"); });
    EXPECT_NE(e.find("training.device = 'cuda:1': this process sees 0 CUDA devices"), std::string::npos) << e;
    EXPECT_NE(e.find("this libtorch has no CUDA"), std::string::npos) << e;
  }
  for (const char* bad : {"gpu", "cuda:", "cuda:x", "CPU", ""}) {
    EXPECT_NE(error_of([bad] { resolve_device(bad); }).find("must be auto, cpu, cuda or cuda:N"), std::string::npos)
        << bad;
  }
}

TEST(SpeedOptions, Fp16NeedsCudaBf16RunsOnTheCpu) {
  const torch::Device cpu(torch::kCPU);
  EXPECT_NE(error_of([&] { check_speed_options(config::MixedPrecision::kFp16, cpu); }).find("needs a CUDA device"),
            std::string::npos);
  EXPECT_NO_THROW(check_speed_options(config::MixedPrecision::kBf16, cpu));
  EXPECT_NO_THROW(check_speed_options(config::MixedPrecision::kNone, cpu));
}

TEST(AutocastScope, Bf16MatmulsInsideFloatAfterNestingRestored) {
  const torch::Device cpu(torch::kCPU);
  const auto a = torch::ones({4, 4}), b = torch::ones({4, 4});
  EXPECT_EQ(torch::mm(a, b).scalar_type(), torch::kFloat);
  {
    AutocastScope outer(cpu, config::MixedPrecision::kBf16);
    EXPECT_EQ(torch::mm(a, b).scalar_type(), torch::kBFloat16);
    {
      AutocastScope none(cpu, config::MixedPrecision::kNone);  // changes nothing
      EXPECT_EQ(torch::mm(a, b).scalar_type(), torch::kBFloat16);
    }
    {
      AutocastScope inner(cpu, config::MixedPrecision::kBf16);
      EXPECT_EQ(torch::mm(a, b).scalar_type(), torch::kBFloat16);
    }
    EXPECT_EQ(torch::mm(a, b).scalar_type(), torch::kBFloat16);  // the inner scope left the outer one on
  }
  EXPECT_EQ(torch::mm(a, b).scalar_type(), torch::kFloat);
}

TEST(LossScaler, UnscalesSkipsNonFiniteStepsAndGrowsAfterAnInterval) {
  LossScaler scaler(8.0, /*growth_interval=*/3);
  auto w = torch::zeros({3}, torch::requires_grad());
  (w * torch::tensor({1.0f, 2.0f, 3.0f})).sum().mul(scaler.scale()).backward();
  EXPECT_TRUE(scaler.unscale({w}));
  EXPECT_TRUE(torch::allclose(w.grad(), torch::tensor({1.0f, 2.0f, 3.0f})));
  scaler.update(true);
  scaler.update(true);
  EXPECT_EQ(scaler.scale(), 8.0);
  scaler.update(true);  // the third finite step in a row
  EXPECT_EQ(scaler.scale(), 16.0);
  w.mutable_grad().fill_(std::numeric_limits<float>::infinity());
  EXPECT_FALSE(scaler.unscale({w}));
  scaler.update(false);
  EXPECT_EQ(scaler.scale(), 8.0);
  EXPECT_THROW(LossScaler(0.0), std::invalid_argument);
}

TEST(ChannelsLast, ConvWeightsChangeLayoutNotValues) {
  torch::nn::Conv2d conv(torch::nn::Conv2dOptions(3, 5, 3));
  const auto before = conv->weight.clone();
  to_channels_last(*conv);
  EXPECT_TRUE(conv->weight.is_contiguous(torch::MemoryFormat::ChannelsLast));
  EXPECT_TRUE(torch::equal(conv->weight, before));
}

// Every tensor of SGD's and Adam's state follows the model to another device (the meta
// device stands in for a GPU here: a move that missed one would leave it on the CPU).
TEST(MoveOptimizerState, EveryStateTensorMoves) {
  for (const bool adam : {false, true}) {
    SCOPED_TRACE(adam ? "adam" : "sgd");
    auto w = torch::ones({2, 2}, torch::requires_grad());
    std::unique_ptr<torch::optim::Optimizer> opt;
    if (adam) {
      opt = std::make_unique<torch::optim::Adam>(std::vector<torch::Tensor>{w}, torch::optim::AdamOptions(0.1).amsgrad(true));
    } else {
      opt = std::make_unique<torch::optim::SGD>(std::vector<torch::Tensor>{w}, torch::optim::SGDOptions(0.1).momentum(0.9));
    }
    w.sum().backward();
    opt->step();
    ASSERT_EQ(opt->state().size(), 1u);
    move_optimizer_state(*opt, torch::Device(torch::kMeta));
    const auto& state = *opt->state().begin()->second;
    if (adam) {
      const auto& s = static_cast<const torch::optim::AdamParamState&>(state);
      EXPECT_TRUE(s.exp_avg().is_meta());
      EXPECT_TRUE(s.exp_avg_sq().is_meta());
      EXPECT_TRUE(s.max_exp_avg_sq().is_meta());
    } else {
      EXPECT_TRUE(static_cast<const torch::optim::SGDParamState&>(state).momentum_buffer().is_meta());
    }
  }
}

TEST(ToDevice, SameDeviceIsTheSameTensor) {
  const auto t = torch::ones({2});
  EXPECT_TRUE(to_device(t, torch::Device(torch::kCPU)).is_same(t));
  torch::nn::Linear lin(2, 2);
  EXPECT_EQ(device_of(*lin), torch::Device(torch::kCPU));
}

}  // namespace
}  // namespace covernet::train
