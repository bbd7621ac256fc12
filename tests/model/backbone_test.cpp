#include "covernet/model/backbone.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

#include "covernet/core/error.hpp"
#include "covernet/model/state_dict.hpp"
#include "../support/test_paths.hpp"

namespace covernet::model {
namespace {

std::filesystem::path fixture(const std::string& name) {
  return std::filesystem::path(COVERNET_SOURCE_DIR) / "tests/model/data" / name;
}

// name -> shape of torchvision's state dict (tests/model/make_fixtures.py wrote the list).
std::vector<std::pair<std::string, std::vector<std::int64_t>>> torchvision_keys(const std::string& net) {
  std::ifstream in(fixture("torchvision_" + net + "_keys.txt"));
  EXPECT_TRUE(in) << "missing fixture for " << net;
  std::vector<std::pair<std::string, std::vector<std::int64_t>>> out;
  std::string line;
  while (std::getline(in, line)) {
    const auto space = line.find(' ');
    std::vector<std::int64_t> shape;
    std::stringstream dims(line.substr(space + 1));
    for (std::string d; std::getline(dims, d, ',');) shape.push_back(std::stoll(d));
    out.emplace_back(line.substr(0, space), shape);
  }
  return out;
}

std::map<std::string, torch::Tensor> named_tensors(const torch::nn::Module& m) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& p : m.named_parameters()) out[p.key()] = p.value();
  for (const auto& b : m.named_buffers()) out[b.key()] = b.value();
  return out;
}

class ResNetLayout : public ::testing::TestWithParam<std::string> {};

// Every torchvision entry but the classifier exists with the same shape, and nothing else.
TEST_P(ResNetLayout, NamesAndShapesAreTorchvisions) {
  const auto net = make_backbone(GetParam());
  const auto ours = named_tensors(*net);
  std::size_t matched = 0;
  for (const auto& [name, shape] : torchvision_keys(GetParam())) {
    if (name == "fc.weight" || name == "fc.bias") continue;
    const auto it = ours.find(name);
    ASSERT_NE(it, ours.end()) << name;
    EXPECT_EQ(it->second.sizes().vec(), shape) << name;
    ++matched;
  }
  EXPECT_EQ(matched, ours.size());
}

INSTANTIATE_TEST_SUITE_P(Backbones, ResNetLayout, ::testing::Values("resnet18", "resnet34", "resnet50"));

TEST(Backbone, PooledFeatureShapes) {
  torch::manual_seed(1);
  struct Case {
    const char* name;
    int size;
    std::int64_t dim;
  };
  for (const Case c : {Case{"tiny", 32, 64}, Case{"resnet18", 64, 512}, Case{"resnet34", 64, 512},
                       Case{"resnet50", 64, 2048}}) {
    auto net = make_backbone(c.name);
    net->eval();
    torch::NoGradGuard no_grad;
    const auto y = net->forward(torch::rand({2, 3, c.size, c.size}));
    EXPECT_EQ(y.sizes().vec(), (std::vector<std::int64_t>{2, c.dim})) << c.name;
    EXPECT_EQ(net->feature_dim(), c.dim) << c.name;
    // After ReLU and average pooling every feature is >= 0.
    EXPECT_GE(y.min().item<float>(), 0.0f) << c.name;
  }
  EXPECT_THROW(make_backbone("vgg16"), std::invalid_argument);
}

TEST(Backbone, TorchvisionInitialisation) {
  torch::manual_seed(2);
  const auto net = make_backbone("resnet18");
  const auto t = named_tensors(*net);
  // Kaiming normal, fan_out, ReLU gain: std = sqrt(2 / (out_channels * k * k)).
  const double expected_std = std::sqrt(2.0 / (64.0 * 7 * 7));
  EXPECT_NEAR(t.at("conv1.weight").std().item<double>(), expected_std, 0.05 * expected_std);
  EXPECT_TRUE(t.at("layer2.0.bn1.weight").eq(1).all().item<bool>());
  EXPECT_TRUE(t.at("layer2.0.bn1.bias").eq(0).all().item<bool>());
}

TEST(BackboneWeights, RoundTripRestoresTheModel) {
  const auto dir = covernet::testing::temp_dir("backbone_round_trip");
  torch::manual_seed(3);
  auto a = make_backbone("tiny");
  // Train-mode passes move BN statistics away from their initial values.
  for (int i = 0; i < 3; ++i) a->forward(torch::rand({4, 3, 16, 16}));
  save_state_dict(*a, dir / "tiny.pt");
  torch::manual_seed(4);
  auto b = make_backbone("tiny");
  load_state_dict(*b, dir / "tiny.pt");
  const auto ta = named_tensors(*a), tb = named_tensors(*b);
  ASSERT_EQ(ta.size(), tb.size());
  for (const auto& [name, t] : ta) EXPECT_TRUE(torch::equal(t, tb.at(name))) << name;
  a->eval(), b->eval();
  torch::NoGradGuard no_grad;
  const auto x = torch::rand({2, 3, 16, 16});
  EXPECT_TRUE(torch::equal(a->forward(x), b->forward(x)));
  std::filesystem::remove_all(dir);
}

std::string load_error(torch::nn::Module& m, const std::filesystem::path& p) {
  try {
    load_state_dict(m, p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

TEST(BackboneWeights, MismatchesNameTheFileAndKey) {
  const auto dir = covernet::testing::temp_dir("backbone_mismatch");
  auto tiny = make_backbone("tiny");
  const auto before = named_tensors(*tiny).at("features.0.weight").clone();

  // A ResNet-18 file for the tiny net: the first missing key is named.
  save_state_dict(*make_backbone("resnet18"), dir / "r18.pt");
  std::string e = load_error(*tiny, dir / "r18.pt");
  EXPECT_NE(e.find("r18.pt"), std::string::npos) << e;
  EXPECT_NE(e.find("'features.0.weight'"), std::string::npos) << e;
  EXPECT_NE(e.find("missing"), std::string::npos) << e;

  // Same keys, one of the wrong shape: both shapes are in the message.
  NamedTensors tensors;
  for (const auto& [name, t] : named_tensors(*tiny)) tensors.emplace_back(name, t.clone());
  for (auto& [name, t] : tensors) {
    if (name == "features.3.weight") t = torch::zeros({32, 16, 5, 5});
  }
  write_state_dict(dir / "shape.pt", tensors);
  e = load_error(*tiny, dir / "shape.pt");
  EXPECT_NE(e.find("shape.pt"), std::string::npos) << e;
  EXPECT_NE(e.find("'features.3.weight'"), std::string::npos) << e;
  EXPECT_NE(e.find("[32, 16, 5, 5]"), std::string::npos) << e;
  EXPECT_NE(e.find("[32, 16, 3, 3]"), std::string::npos) << e;

  // An extra key other than torchvision's classifier is an error; fc.* is skipped.
  for (auto& [name, t] : tensors) {
    if (name == "features.3.weight") t = torch::zeros({32, 16, 3, 3});
  }
  auto with_fc = tensors;
  with_fc.emplace_back("fc.weight", torch::zeros({1000, 64}));
  with_fc.emplace_back("fc.bias", torch::zeros({1000}));
  write_state_dict(dir / "fc.pt", with_fc);
  EXPECT_EQ(load_error(*tiny, dir / "fc.pt"), "no error");
  auto extra = tensors;
  extra.emplace_back("head.weight", torch::zeros({3}));
  write_state_dict(dir / "extra.pt", extra);
  e = load_error(*tiny, dir / "extra.pt");
  EXPECT_NE(e.find("'head.weight'"), std::string::npos) << e;

  // NaN weights are refused, and a failed load leaves the module unchanged.
  auto with_nan = tensors;
  for (auto& [name, t] : with_nan) {
    if (name == "features.0.weight") t = torch::full_like(t, std::nanf(""));
  }
  write_state_dict(dir / "nan.pt", with_nan);
  tiny = make_backbone("tiny");
  const auto fresh = named_tensors(*tiny).at("features.0.weight").clone();
  e = load_error(*tiny, dir / "nan.pt");
  EXPECT_NE(e.find("NaN"), std::string::npos) << e;
  EXPECT_TRUE(torch::equal(named_tensors(*tiny).at("features.0.weight"), fresh));
  (void)before;
  std::filesystem::remove_all(dir);
}

// The real thing: torchvision's resnet18 state dict (torch.save from Python) loads 1:1
// and our forward reproduces torchvision's pooled features. Needs Debian's python3-torch
// and python3-torchvision; skips without them.
TEST(BackboneWeights, TorchvisionResNet18GivesTorchvisionsFeatures) {
  const char* python = std::getenv("COVERNET_PYTHON") ? std::getenv("COVERNET_PYTHON") : "/usr/bin/python3";
  const std::string probe = std::string(python) + " -c 'import torch, torchvision' >/dev/null 2>&1";
  if (std::system(probe.c_str()) != 0) GTEST_SKIP() << python << " lacks torch/torchvision (python3-torch, python3-torchvision)";
  const auto dir = covernet::testing::temp_dir("backbone_torchvision");
  const std::string cmd = std::string(python) + " " + COVERNET_SOURCE_DIR + "/tests/model/make_fixtures.py --resnet18 " +
                          dir.string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  auto net = make_backbone("resnet18");
  load_state_dict(*net, dir / "resnet18.pt");
  net->eval();
  std::map<std::string, torch::Tensor> io;
  for (auto& [name, t] : read_state_dict(dir / "resnet18_io.pt")) io[name] = t;
  torch::NoGradGuard no_grad;
  const auto ours = net->forward(io.at("images"));
  ASSERT_EQ(ours.sizes(), io.at("features").sizes());
  const double max_diff = (ours - io.at("features")).abs().max().item<double>();
  EXPECT_LT(max_diff, 1e-4) << "largest feature " << io.at("features").abs().max().item<double>();
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace covernet::model
