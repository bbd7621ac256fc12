// Fine-tuning (train/init_weights.hpp): a CoverNet on the tiny backbone (BatchNorm
// included) trained briefly on the synthetic samples is the "pretrained" checkpoint;
// fresh models of the same or another set load it, and fine-tune runs start from it.

#include "covernet/train/init_weights.hpp"

#include <gtest/gtest.h>

#include <map>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/train/trainer.hpp"
#include "covernet/trajset/set_io.hpp"
#include "../support/test_paths.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

// K straight and curving 12-point trajectories (agent frame, metres); `bend` moves the
// curving ones, so that two sets of one size can differ.
fs::path write_set(const fs::path& dir, const std::string& name, int k, double bend = 0.3) {
  std::vector<float> xy;
  for (int i = 0; i < k; ++i) {
    const double v = 4.0 * i / std::max(k - 1, 1), c = (i % 2 == 0 ? 0.0 : bend);
    for (int t = 1; t <= testing::kTinyHorizon; ++t) {
      const double ts = 0.5 * t;
      xy.push_back(static_cast<float>(c * ts * ts));
      xy.push_back(static_cast<float>(v * ts));
    }
  }
  const fs::path path = dir / (name + ".npy");
  trajset::write_trajectory_set_npy(path, trajset::TrajectorySet(k, testing::kTinyHorizon, xy));
  return path;
}

TrainConfig covernet_config(const fs::path& set, std::uint64_t seed) {
  TrainConfig c = testing::tiny_config();
  c.model.kind = config::ModelKind::kCoverNet;
  c.model.num_modes = 0;
  c.model.backbone = config::Backbone::kTiny;
  c.model.trajectory_set = set;
  c.epochs = 1;
  c.seed = seed;
  c.optimizer = config::Optimizer::kAdam;
  c.lr = 1e-3;
  return c;
}

TrainInputs inputs() {
  return testing::tiny_inputs(16, 21, 4);  // make_model: model::make_model, from the config's set file
}

RunOptions quiet(bool resume = false) {
  set_compute_threads(1);
  RunOptions o;
  o.resume = resume;
  o.show_progress = false;
  return o;
}

// The pretrained run, shared by the tests: a set of 6 elements, seed 1.
struct Pretrained {
  fs::path dir, set6, checkpoint;
  std::map<std::string, torch::Tensor> state;  // its weights by name
};
const Pretrained& pretrained() {
  static const Pretrained p = [] {
    Pretrained out;
    out.dir = testing::temp_dir("init_pretrain");
    out.set6 = write_set(out.dir, "set6", 6);
    const TrainResult r = train_on(covernet_config(out.set6, 1), inputs(), out.dir / "run", quiet());
    out.checkpoint = r.best_checkpoint;
    const LoadedModel m = load_checkpoint_model(out.checkpoint);
    for (const auto& t : m.model->named_parameters(true)) out.state[t.key()] = t.value().clone();
    for (const auto& t : m.model->named_buffers(true)) out.state[t.key()] = t.value().clone();
    return out;
  }();
  return p;
}

std::map<std::string, torch::Tensor> state_of(const torch::nn::Module& m) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& t : m.named_parameters(true)) out[t.key()] = t.value().clone();
  for (const auto& t : m.named_buffers(true)) out[t.key()] = t.value().clone();
  return out;
}

bool starts_with(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }

std::shared_ptr<model::TrajectoryModelImpl> fresh_model(const TrainConfig& c) {
  torch::manual_seed(c.seed);
  return model::make_model(c.model);
}

config::InitConfig init_from(const fs::path& checkpoint) {
  config::InitConfig init;
  init.checkpoint = checkpoint;
  return init;
}

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); });
}

TEST(InitWeights, ReadsACheckpointsTensorsByName) {
  const Pretrained& p = pretrained();
  const CheckpointTensors ck = read_checkpoint_tensors(p.checkpoint);
  ASSERT_EQ(ck.tensors.size(), p.state.size());
  for (const auto& [name, t] : ck.tensors) {
    ASSERT_TRUE(p.state.count(name)) << name;
    EXPECT_TRUE(torch::equal(t, p.state.at(name))) << name;
  }
  EXPECT_TRUE(p.state.count("fc2.weight"));
  EXPECT_TRUE(p.state.count("backbone.features.1.running_mean"));  // buffers too
  EXPECT_EQ(ck.meta.at("state").at("epoch"), 1);
}

TEST(InitWeights, TheSameSetLoadsEveryTensorBeforeAnyStep) {
  const Pretrained& p = pretrained();
  const TrainConfig c = covernet_config(p.set6, 5);  // another seed: other random weights
  const auto net = fresh_model(c);
  ASSERT_FALSE(torch::equal(state_of(*net).at("fc2.weight"), p.state.at("fc2.weight")));
  const InitReport report = load_init_weights(*net, c.model, init_from(p.checkpoint));
  EXPECT_TRUE(report.reinitialised.empty());
  EXPECT_EQ(report.loaded.size() + 1, p.state.size());  // all but the model's own set
  EXPECT_EQ(report.kept, std::vector<std::string>{"trajectory_set"});
  for (const auto& [name, t] : state_of(*net)) EXPECT_TRUE(torch::equal(t, p.state.at(name))) << name;
  ASSERT_EQ(report.lines.size(), 1u);
  EXPECT_EQ(report.lines[0], "covernet train: init: loaded " + std::to_string(p.state.size() - 1) + " of " +
                                 std::to_string(p.state.size()) + " tensors (load all) from " +
                                 p.checkpoint.string() + " (a covernet with backbone tiny after 1 epochs)");
}

TEST(InitWeights, AnotherSetSizeReinitialisesTheHeadAndSaysSo) {
  const Pretrained& p = pretrained();
  const fs::path set9 = write_set(p.dir, "set9", 9);
  const TrainConfig c = covernet_config(set9, 5);
  const auto net = fresh_model(c);
  const auto before = state_of(*net);
  const InitReport report = load_init_weights(*net, c.model, init_from(p.checkpoint));
  ASSERT_EQ(report.reinitialised.size(), 2u);
  EXPECT_EQ(report.reinitialised[0].name, "fc2.weight");
  EXPECT_EQ(report.reinitialised[0].checkpoint_shape, (std::vector<std::int64_t>{6, 4096}));
  EXPECT_EQ(report.reinitialised[0].model_shape, (std::vector<std::int64_t>{9, 4096}));
  EXPECT_EQ(report.reinitialised[1].name, "fc2.bias");
  for (const auto& [name, t] : state_of(*net)) {
    if (starts_with(name, "fc2.") || name == "trajectory_set") {
      EXPECT_TRUE(torch::equal(t, before.at(name))) << name << " is not as freshly built";
    } else {
      EXPECT_TRUE(torch::equal(t, p.state.at(name))) << name << " is not the checkpoint's";
    }
  }
  ASSERT_EQ(report.lines.size(), 3u);
  EXPECT_EQ(report.lines[1],
            "covernet train: init: fc2.weight re-initialised: the checkpoint's is [6, 4096], this model's [9, 4096] "
            "(the set-dependent head: another trajectory set ([6, 12, 2] against [9, 12, 2]))");

  config::InitConfig strict = init_from(p.checkpoint);
  strict.head = config::InitHead::kError;
  const std::string e = error_of([&] { load_init_weights(*fresh_model(c), c.model, strict); });
  EXPECT_NE(e.find(p.checkpoint.string() + ": init.head is \"error\" and 2 tensors do not fit this model: "
                                           "fc2.weight [6, 4096] against [9, 4096]"),
            std::string::npos)
      << e;
}

TEST(InitWeights, ASetOfTheSameSizeWithOtherElementsReinitialisesTheHeadToo) {
  const Pretrained& p = pretrained();
  const fs::path other6 = write_set(p.dir, "other6", 6, /*bend=*/-0.2);
  const TrainConfig c = covernet_config(other6, 5);
  const auto net = fresh_model(c);
  const auto before = state_of(*net);
  const InitReport report = load_init_weights(*net, c.model, init_from(p.checkpoint));
  ASSERT_EQ(report.reinitialised.size(), 2u);
  EXPECT_EQ(report.reinitialised[0].checkpoint_shape, report.reinitialised[0].model_shape);
  EXPECT_NE(report.reinitialised[0].why.find("another trajectory set of the same size"), std::string::npos);
  EXPECT_TRUE(torch::equal(state_of(*net).at("fc2.weight"), before.at("fc2.weight")));
  EXPECT_TRUE(torch::equal(state_of(*net).at("fc1.weight"), p.state.at("fc1.weight")));
}

TEST(InitWeights, BackboneOnlyLeavesTheHeadsFreshAndMayComeFromAnotherKind) {
  const Pretrained& p = pretrained();
  TrainConfig c = covernet_config(p.set6, 5);
  c.model.kind = config::ModelKind::kMtp;  // MTP from CoverNet's backbone
  c.model.num_modes = 3;
  c.model.trajectory_set.clear();
  const auto net = fresh_model(c);
  const auto before = state_of(*net);
  config::InitConfig init = init_from(p.checkpoint);
  init.load = config::InitLoad::kBackbone;
  const InitReport report = load_init_weights(*net, c.model, init);
  EXPECT_TRUE(report.reinitialised.empty());
  std::size_t backbone = 0;
  for (const auto& [name, t] : state_of(*net)) {
    if (starts_with(name, "backbone.")) {
      ++backbone;
      EXPECT_TRUE(torch::equal(t, p.state.at(name))) << name;
    } else {
      EXPECT_TRUE(torch::equal(t, before.at(name))) << name;
    }
  }
  EXPECT_EQ(report.loaded.size(), backbone);
  EXPECT_EQ(report.kept, (std::vector<std::string>{"fc1.weight", "fc1.bias", "fc2.weight", "fc2.bias"}));

  // The whole model of another kind, or another backbone: refused, naming both.
  EXPECT_EQ(error_of([&] { load_init_weights(*fresh_model(c), c.model, init_from(p.checkpoint)); }),
            p.checkpoint.string() + ": init.checkpoint: holds a covernet with backbone tiny; this run trains mtp "
                                    "(load \"all\" needs the same kind; \"load\": \"backbone\" takes the backbone only)");
  config::ModelConfig resnet = c.model;
  resnet.backbone = config::Backbone::kResNet18;
  EXPECT_EQ(error_of([&] { load_init_weights(*net, resnet, init); }),
            p.checkpoint.string() + ": init.checkpoint: holds a covernet with backbone tiny; this run's backbone is "
                                    "resnet18 (init needs the same backbone)");
}

TEST(InitWeights, FreezingAPrefixThatNamesNothingIsRefused) {
  const Pretrained& p = pretrained();
  const TrainConfig c = covernet_config(p.set6, 5);
  config::InitConfig init = init_from(p.checkpoint);
  init.freeze = {"backbone.layer9"};
  const std::string e = error_of([&] { freeze_parameters(*fresh_model(c), init); });
  EXPECT_EQ(e.rfind("config: init.freeze: 'backbone.layer9' names no parameter of the model (backbone.features.0.weight", 0),
            0u)
      << e;
  init.freeze = {"backbone", "fc1", "fc2"};
  EXPECT_EQ(error_of([&] { freeze_parameters(*fresh_model(c), init); }),
            "config: init.freeze: freezes every parameter; nothing would train");
}

// A fine-tune run of the pretrained checkpoint on another set size, backbone frozen.
TrainConfig fine_tune_config(const fs::path& set, const fs::path& checkpoint) {
  TrainConfig c = covernet_config(set, 3);
  c.epochs = 2;
  c.init.checkpoint = checkpoint;
  c.init.freeze = {"backbone"};
  return c;
}

TEST(InitWeights, AFrozenBackboneStaysTheCheckpointsWhileTheRestTrains) {
  const Pretrained& p = pretrained();
  const fs::path set9 = write_set(p.dir, "set9", 9);
  const TrainConfig c = fine_tune_config(set9, p.checkpoint);
  std::map<std::string, torch::Tensor> after;
  TrainTestHooks hooks;
  hooks.on_return = [&](const model::TrajectoryModelImpl& m) { after = state_of(m); };
  const fs::path dir = testing::temp_dir("init_frozen");
  train_on(c, inputs(), dir, quiet(), hooks);
  std::size_t frozen = 0;
  for (const auto& [name, t] : after) {
    if (starts_with(name, "backbone.")) {
      ++frozen;
      // Weights and BatchNorm running statistics alike: the frozen part ran in eval mode.
      EXPECT_TRUE(torch::equal(t, p.state.at(name))) << name << " changed";
    } else if (starts_with(name, "fc1.")) {
      EXPECT_FALSE(torch::equal(t, p.state.at(name))) << name << " did not train";
    }
  }
  EXPECT_GT(frozen, 6u);
  // The run says what it loaded from where, and records init in its config.
  const json init = json::parse(io::read_file(dir / "init.json"));
  EXPECT_EQ(init.at("checkpoint"), p.checkpoint.string());
  EXPECT_EQ(init.at("reinitialised").size(), 2u);
  EXPECT_EQ(init.at("reinitialised")[0].at("name"), "fc2.weight");
  const LoadedModel best = load_checkpoint_model(dir / "best.pt");
  EXPECT_EQ(best.config.init.checkpoint, p.checkpoint);
  EXPECT_EQ(best.config.init.freeze, std::vector<std::string>{"backbone"});
  EXPECT_EQ(best.meta.at("config").at("init").at("freeze"), "backbone");
}

TEST(InitWeights, AResumedFineTuneContinuesFromItsOwnCheckpointNotFromInit) {
  const Pretrained& p = pretrained();
  const fs::path set9 = write_set(p.dir, "set9", 9);
  TrainConfig c = fine_tune_config(set9, p.checkpoint);
  c.init.freeze.clear();  // everything trains: a re-applied init would show anywhere
  std::vector<torch::Tensor> whole, resumed;
  const auto keep = [](std::vector<torch::Tensor>& into) {
    TrainTestHooks h;
    h.on_return = [&into](const model::TrajectoryModelImpl& m) {
      into.clear();
      for (const auto& t : model_state_tensors(m)) into.push_back(t.clone());
    };
    return h;
  };
  const fs::path whole_dir = testing::temp_dir("init_whole");
  train_on(c, inputs(), whole_dir, quiet(), keep(whole));
  const fs::path dir = testing::temp_dir("init_resumed");
  TrainTestHooks stop = keep(resumed);
  stop.stop_after_steps = 5;  // mid-epoch 2 (4 steps an epoch), after the checkpoint of step 4
  train_on(c, inputs(), dir, quiet(), stop);
  fs::remove(dir / "init.json");  // written once, by the fresh start
  train_on(c, inputs(), dir, quiet(/*resume=*/true), keep(resumed));
  EXPECT_FALSE(fs::exists(dir / "init.json")) << "the resumed run applied init again";
  ASSERT_EQ(whole.size(), resumed.size());
  for (std::size_t i = 0; i < whole.size(); ++i) EXPECT_TRUE(torch::equal(whole[i], resumed[i])) << "tensor " << i;
  // And the fine-tune did start from the checkpoint, not from random weights.
  const json init = json::parse(io::read_file(whole_dir / "init.json"));
  EXPECT_EQ(init.at("loaded").size() + 3, p.state.size());  // all but fc2.weight, fc2.bias, trajectory_set
}

}  // namespace
}  // namespace covernet::train
