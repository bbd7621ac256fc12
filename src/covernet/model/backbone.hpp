#pragma once
// Image backbones of the learned models (paper §4.2: ResNet-50 on 500 x 500 rasters; the
// devkit offers ResNet-18/34/50): conv1 .. conv5 of torchvision's ResNets, written with
// libtorch modules, followed by global average pooling, plus a tiny network for tests
// and demos.
//
// Input: images [B, 3, rows, cols] float32 in [0, 1] (RGB). Every backbone first applies
// the ImageNet normalisation torchvision's weights were trained with,
// (x - mean) / std per channel, mean (0.485, 0.456, 0.406), std (0.229, 0.224, 0.225), so
// that user-supplied ImageNet weights see the inputs they expect. Output: [B, F] pooled
// conv5 features (F = 512 for ResNet-18/34, 2048 for ResNet-50, 64 for "tiny").
//
// Parameter and buffer names are exactly torchvision's (conv1.weight, bn1.running_mean,
// layer1.0.conv1.weight, layer2.0.downsample.0.weight, ...), so a torchvision ResNet
// state dict maps 1:1 (its fc.* classifier, which the backbone does not have, is skipped).

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include <torch/torch.h>

#include "covernet/config/kinds.hpp"

namespace covernet::model {


class BackboneImpl : public torch::nn::Module {
 public:
  // [B, 3, H, W] in [0, 1] -> [B, feature_dim()].
  virtual torch::Tensor forward(const torch::Tensor& images) = 0;
  virtual std::int64_t feature_dim() const = 0;
};

// torchvision's BasicBlock (ResNet-18/34): two 3x3 convolutions, stride on the first.
class BasicBlockImpl : public torch::nn::Module {
 public:
  static constexpr std::int64_t kExpansion = 1;
  BasicBlockImpl(std::int64_t in_planes, std::int64_t planes, std::int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  torch::nn::Sequential downsample{nullptr};  // 1x1 conv + BN when the shape changes
};
TORCH_MODULE(BasicBlock);

// torchvision's Bottleneck (ResNet-50, "v1.5": the stride sits on the 3x3 convolution).
class BottleneckImpl : public torch::nn::Module {
 public:
  static constexpr std::int64_t kExpansion = 4;
  BottleneckImpl(std::int64_t in_planes, std::int64_t planes, std::int64_t stride);
  torch::Tensor forward(const torch::Tensor& x);

 private:
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr}, bn3{nullptr};
  torch::nn::Sequential downsample{nullptr};
};
TORCH_MODULE(Bottleneck);

// ResNet-18/34/50 up to conv5 (layer4) + global average pooling. Initialised as
// torchvision does: Kaiming normal (fan_out, ReLU) convolutions, BN weight 1, bias 0.
class ResNetImpl : public BackboneImpl {
 public:
  explicit ResNetImpl(const std::string& name);  // resnet18 | resnet34 | resnet50
  torch::Tensor forward(const torch::Tensor& images) override;
  std::int64_t feature_dim() const override { return feature_dim_; }

 private:
  torch::nn::Conv2d conv1{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr};
  torch::nn::MaxPool2d maxpool{nullptr};
  torch::nn::Sequential layer1{nullptr}, layer2{nullptr}, layer3{nullptr}, layer4{nullptr};
  std::int64_t feature_dim_ = 0;
};

// "tiny": three stride-2 3x3 conv + BN + ReLU stages (16, 32, 64 channels) + global
// average pooling; F = 64. For tests and demos on small images (>= 8 x 8).
class TinyBackboneImpl : public BackboneImpl {
 public:
  TinyBackboneImpl();
  torch::Tensor forward(const torch::Tensor& images) override;
  std::int64_t feature_dim() const override { return 64; }

 private:
  torch::nn::Sequential features{nullptr};
};

// A backbone by name; std::invalid_argument for an unknown name.
std::shared_ptr<BackboneImpl> make_backbone(const std::string& name);
std::shared_ptr<BackboneImpl> make_backbone(config::Backbone backbone);

// Loads a state dict into `module` (a backbone): a file written by Python's
// `torch.save(model.state_dict(), path)` (the zip format of torch >= 1.6, e.g.
// torchvision's ImageNet ResNet weights) or by save_state_dict below (read by
// state_dict.hpp's read_state_dict). Every parameter
// and buffer of the module must be in the file with the same shape; file entries the
// module lacks are an error, except torchvision's classifier "fc.weight"/"fc.bias".
// Floating-point tensors of any precision are converted to float32. Throws InputError
// naming the file and the first missing, unexpected or mis-shaped key (both shapes).
void load_state_dict(torch::nn::Module& module, const std::filesystem::path& path);

// Writes the module's parameters and buffers as a state dict {name: tensor} that
// Python's torch.load and load_state_dict read (state_dict.hpp), atomically.
void save_state_dict(const torch::nn::Module& module, const std::filesystem::path& path);

}  // namespace covernet::model
