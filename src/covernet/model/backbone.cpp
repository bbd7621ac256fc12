#include "covernet/model/backbone.hpp"

#include <map>
#include <sstream>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/model/state_dict.hpp"

namespace covernet::model {

namespace nn = torch::nn;

namespace {

nn::Conv2d conv(std::int64_t in, std::int64_t out, std::int64_t kernel, std::int64_t stride, std::int64_t padding) {
  return nn::Conv2d(nn::Conv2dOptions(in, out, kernel).stride(stride).padding(padding).bias(false));
}

nn::Sequential downsample_if_needed(std::int64_t in_planes, std::int64_t out_planes, std::int64_t stride) {
  if (stride == 1 && in_planes == out_planes) return nn::Sequential(nullptr);
  // Named "0" (conv) and "1" (BN), as torchvision's downsample Sequential.
  return nn::Sequential(conv(in_planes, out_planes, /*kernel=*/1, stride, /*padding=*/0), nn::BatchNorm2d(out_planes));
}

// (x - mean) / std per channel, ImageNet statistics (torchvision's weights).
torch::Tensor imagenet_normalise(const torch::Tensor& images) {
  if (images.dim() != 4 || images.size(1) != 3) {
    std::ostringstream os;
    os << "images: expected [B, 3, rows, cols], got " << images.sizes();
    throw InputError(os.str());
  }
  const auto opts = images.options();
  const auto mean = torch::tensor({0.485f, 0.456f, 0.406f}, opts).view({1, 3, 1, 1});
  const auto std = torch::tensor({0.229f, 0.224f, 0.225f}, opts).view({1, 3, 1, 1});
  return (images - mean) / std;
}

std::string shape_of(const torch::Tensor& t) {
  std::ostringstream os;
  os << t.sizes();
  return os.str();
}

}  // namespace


BasicBlockImpl::BasicBlockImpl(std::int64_t in_planes, std::int64_t planes, std::int64_t stride)
    : conv1(conv(in_planes, planes, 3, stride, 1)),
      conv2(conv(planes, planes, 3, 1, 1)),
      bn1(planes),
      bn2(planes),
      downsample(downsample_if_needed(in_planes, planes * kExpansion, stride)) {
  register_module("conv1", conv1);
  register_module("bn1", bn1);
  register_module("conv2", conv2);
  register_module("bn2", bn2);
  if (downsample) register_module("downsample", downsample);
}

torch::Tensor BasicBlockImpl::forward(const torch::Tensor& x) {
  auto out = torch::relu(bn1(conv1(x)));
  out = bn2(conv2(out));
  out = out + (downsample ? downsample->forward(x) : x);
  return torch::relu(out);
}

BottleneckImpl::BottleneckImpl(std::int64_t in_planes, std::int64_t planes, std::int64_t stride)
    : conv1(conv(in_planes, planes, 1, 1, 0)),
      conv2(conv(planes, planes, 3, stride, 1)),
      conv3(conv(planes, planes * kExpansion, 1, 1, 0)),
      bn1(planes),
      bn2(planes),
      bn3(planes * kExpansion),
      downsample(downsample_if_needed(in_planes, planes * kExpansion, stride)) {
  register_module("conv1", conv1);
  register_module("bn1", bn1);
  register_module("conv2", conv2);
  register_module("bn2", bn2);
  register_module("conv3", conv3);
  register_module("bn3", bn3);
  if (downsample) register_module("downsample", downsample);
}

torch::Tensor BottleneckImpl::forward(const torch::Tensor& x) {
  auto out = torch::relu(bn1(conv1(x)));
  out = torch::relu(bn2(conv2(out)));
  out = bn3(conv3(out));
  out = out + (downsample ? downsample->forward(x) : x);
  return torch::relu(out);
}

ResNetImpl::ResNetImpl(const std::string& name) {
  std::array<int, 4> blocks{};
  bool bottleneck = false;
  if (name == "resnet18") blocks = {2, 2, 2, 2};
  else if (name == "resnet34") blocks = {3, 4, 6, 3};
  else if (name == "resnet50") blocks = {3, 4, 6, 3}, bottleneck = true;
  else throw std::invalid_argument("ResNet: unknown version '" + name + "' (resnet18, resnet34, resnet50)");

  conv1 = register_module("conv1", conv(3, 64, /*kernel=*/7, /*stride=*/2, /*padding=*/3));
  bn1 = register_module("bn1", nn::BatchNorm2d(64));
  maxpool = register_module("maxpool", nn::MaxPool2d(nn::MaxPool2dOptions(3).stride(2).padding(1)));
  std::int64_t in_planes = 64;
  auto make_layer = [&](std::int64_t planes, int count, std::int64_t stride) {
    nn::Sequential layer;
    for (int b = 0; b < count; ++b) {
      const std::int64_t s = b == 0 ? stride : 1;
      if (bottleneck) {
        layer->push_back(Bottleneck(in_planes, planes, s));
        in_planes = planes * BottleneckImpl::kExpansion;
      } else {
        layer->push_back(BasicBlock(in_planes, planes, s));
        in_planes = planes * BasicBlockImpl::kExpansion;
      }
    }
    return layer;
  };
  layer1 = register_module("layer1", make_layer(64, blocks[0], 1));
  layer2 = register_module("layer2", make_layer(128, blocks[1], 2));
  layer3 = register_module("layer3", make_layer(256, blocks[2], 2));
  layer4 = register_module("layer4", make_layer(512, blocks[3], 2));
  feature_dim_ = in_planes;

  // torchvision's initialisation.
  torch::NoGradGuard no_grad;
  for (auto& m : modules(/*include_self=*/false)) {
    if (auto* c = m->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(c->weight, /*a=*/0.0, torch::kFanOut, torch::kReLU);
    } else if (auto* b = m->as<nn::BatchNorm2d>()) {
      nn::init::ones_(b->weight);
      nn::init::zeros_(b->bias);
    }
  }
}

torch::Tensor ResNetImpl::forward(const torch::Tensor& images) {
  auto x = imagenet_normalise(images);
  x = maxpool(torch::relu(bn1(conv1(x))));
  x = layer4->forward(layer3->forward(layer2->forward(layer1->forward(x))));
  return torch::adaptive_avg_pool2d(x, {1, 1}).flatten(1);
}

TinyBackboneImpl::TinyBackboneImpl() {
  features = register_module(
      "features", nn::Sequential(conv(3, 16, 3, 2, 1), nn::BatchNorm2d(16), nn::ReLU(),
                                 conv(16, 32, 3, 2, 1), nn::BatchNorm2d(32), nn::ReLU(),
                                 conv(32, 64, 3, 2, 1), nn::BatchNorm2d(64), nn::ReLU()));
}

torch::Tensor TinyBackboneImpl::forward(const torch::Tensor& images) {
  return torch::adaptive_avg_pool2d(features->forward(imagenet_normalise(images)), {1, 1}).flatten(1);
}

std::shared_ptr<BackboneImpl> make_backbone(const std::string& name) {
  if (name == "tiny") return std::make_shared<TinyBackboneImpl>();
  if (name == "resnet18" || name == "resnet34" || name == "resnet50") return std::make_shared<ResNetImpl>(name);
  throw std::invalid_argument("unknown backbone '" + name + "' (resnet18, resnet34, resnet50, tiny)");
}

std::shared_ptr<BackboneImpl> make_backbone(config::Backbone backbone) {
  return make_backbone(std::string(config::name(backbone)));
}

void load_state_dict(torch::nn::Module& module, const std::filesystem::path& path) {
  const std::string where = path.string();
  const NamedTensors file = read_state_dict(path);
  std::map<std::string, torch::Tensor> by_name;
  for (const auto& [name, t] : file) by_name.emplace(name, t);

  // Ours: parameters and buffers, by their dotted names.
  std::vector<std::pair<std::string, torch::Tensor>> ours;
  for (const auto& p : module.named_parameters(/*recurse=*/true)) ours.emplace_back(p.key(), p.value());
  for (const auto& b : module.named_buffers(/*recurse=*/true)) ours.emplace_back(b.key(), b.value());
  std::map<std::string, bool> known;
  for (const auto& [name, t] : ours) known[name] = true;

  // Check everything before changing anything: a failed load leaves the module as it was.
  for (const auto& [name, t] : ours) {
    const auto it = by_name.find(name);
    if (it == by_name.end()) {
      throw InputError(located(where, "weights do not match the backbone: key '" + name + "' (shape " + shape_of(t) +
                                          ") is missing from the file"));
    }
    if (it->second.sizes() != t.sizes()) {
      throw InputError(located(where, "weights do not match the backbone: key '" + name + "' has shape " +
                                          shape_of(it->second) + " in the file, " + shape_of(t) + " in the model"));
    }
    const bool ours_float = t.is_floating_point(), theirs_float = it->second.is_floating_point();
    if (ours_float != theirs_float) {
      throw InputError(located(where, "weights do not match the backbone: key '" + name + "' is " +
                                          std::string(it->second.dtype().name()) + " in the file"));
    }
  }
  for (const auto& [name, t] : file) {
    if (!known.count(name) && name != "fc.weight" && name != "fc.bias") {
      throw InputError(located(where, "weights do not match the backbone: the file has key '" + name + "' (shape " +
                                          shape_of(t) + ") that the backbone lacks"));
    }
  }
  torch::NoGradGuard no_grad;
  for (auto& [name, t] : ours) {
    const torch::Tensor& src = by_name.at(name);
    if (!src.isfinite().all().item<bool>()) {
      throw InputError(located(where, "key '" + name + "' holds NaN or infinite values"));
    }
  }
  for (auto& [name, t] : ours) t.copy_(by_name.at(name).to(t.dtype()));
}

void save_state_dict(const torch::nn::Module& module, const std::filesystem::path& path) {
  NamedTensors tensors;
  for (const auto& p : module.named_parameters(/*recurse=*/true)) tensors.emplace_back(p.key(), p.value());
  for (const auto& b : module.named_buffers(/*recurse=*/true)) tensors.emplace_back(b.key(), b.value());
  write_state_dict(path, tensors);
}

}  // namespace covernet::model
