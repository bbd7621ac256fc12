#include "covernet/train/trainer.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "../support/input_error.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/train/checkpoint.hpp"
#include "covernet/train/memory_plan.hpp"
#include "../support/test_paths.hpp"
#include "tiny_model.hpp"

namespace covernet::train {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

TrainInputs tiny_inputs(int train_samples = 24, int val_samples = 8) {
  TrainInputs in = testing::tiny_inputs(train_samples, 11, val_samples);
  in.make_model = testing::make_tiny_model;
  return in;
}

// One quiet process (whatever the environment says), resumed or not. Like every entry
// point, the test sets the thread count (tiny_config's one thread: bitwise reproducible).
RunOptions run(bool resume) {
  set_compute_threads(testing::tiny_config().threads);
  RunOptions o;
  o.resume = resume;
  o.show_progress = false;
  o.distributed = DistributedEnv{};
  return o;
}

TrainTestHooks quiet(std::int64_t stop_after = 0, std::vector<torch::Tensor>* weights = nullptr) {
  TrainTestHooks h;
  h.stop_after_steps = stop_after;
  if (weights != nullptr) {
    h.on_return = [weights](const model::TrajectoryModelImpl& m) {
      weights->clear();
      for (const auto& t : model_state_tensors(m)) weights->push_back(t.clone());
    };
  }
  return h;
}

std::vector<json> read_log(const fs::path& run_dir) {
  std::vector<json> lines;
  std::istringstream in(io::read_file(run_dir / "log.jsonl"));
  std::string line;
  while (std::getline(in, line)) lines.push_back(json::parse(line));
  return lines;
}

void expect_bitwise_equal(const std::vector<torch::Tensor>& a, const std::vector<torch::Tensor>& b) {
  ASSERT_EQ(a.size(), b.size());
  ASSERT_FALSE(a.empty());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_TRUE(torch::equal(a[i], b[i])) << "tensor " << i << " differs; max |diff| "
                                          << (a[i] - b[i]).abs().max().item<double>();
  }
}

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); });
}

TEST(Trainer, WritesLogBestAndLastWithValidationMetrics) {
  const auto dir = covernet::testing::temp_dir("train_log");
  TrainConfig c = testing::tiny_config();
  c.lr_drop_epochs = {2};
  const TrainResult r = train_on(c, tiny_inputs(), dir, run(false), quiet());
  EXPECT_EQ(r.epochs_done, 3);
  EXPECT_EQ(r.steps_done, 18);  // 24 samples / batch 4 = 6 steps per epoch
  const auto log = read_log(dir);
  ASSERT_EQ(log.size(), 3u);
  double best = std::numeric_limits<double>::infinity();
  int best_epoch = 0;
  for (int e = 0; e < 3; ++e) {
    EXPECT_EQ(log[e].at("epoch"), e + 1);
    EXPECT_EQ(log[e].at("global_step"), 6 * (e + 1));
    EXPECT_DOUBLE_EQ(log[e].at("lr").get<double>(), e < 2 ? 0.01 : 0.001);
    EXPECT_TRUE(std::isfinite(log[e].at("train_loss").get<double>()));
    const json& val = log[e].at("val");
    EXPECT_EQ(val.at("n"), 8);
    const double ade5 = val.at("minADE_5").get<double>();
    // minADE_5 with 3 modes is minADE over all of them: never above minADE_1.
    EXPECT_LE(ade5, val.at("paper").at("minADE_1").get<double>());
    EXPECT_DOUBLE_EQ(ade5, val.at("paper").at("minADE_5").get<double>());
    if (ade5 < best) {
      best = ade5;
      best_epoch = e + 1;
    }
    EXPECT_EQ(log[e].at("best"), best_epoch == e + 1);
  }
  EXPECT_DOUBLE_EQ(r.best_val_min_ade_5, best);
  const LoadedModel best_model = load_checkpoint_model(dir / "best.pt", testing::make_tiny_model);
  EXPECT_EQ(best_model.meta.at("state").at("best_epoch"), best_epoch);
  EXPECT_EQ(best_model.meta.at("state").at("epoch"), best_epoch);
  const LoadedModel last = load_checkpoint_model(dir / "last.pt", testing::make_tiny_model);
  EXPECT_EQ(last.meta.at("state").at("epoch"), 3);
  EXPECT_EQ(last.meta.at("state").at("global_step"), 18);
  EXPECT_EQ(to_json(last.config), to_json(c));
  EXPECT_TRUE(fs::exists(dir / "config.json"));
}

TEST(Trainer, TinyModelOverfitsAFewSamples) {
  const auto dir = covernet::testing::temp_dir("train_overfit");
  TrainConfig c = testing::tiny_config();
  c.epochs = 60;
  c.lr = 0.05;
  c.checkpoint_every_steps = 0;
  const TrainResult r = train_on(c, tiny_inputs(8, 0), dir, run(false), quiet());
  EXPECT_EQ(r.epochs_done, 60);
  const auto log = read_log(dir);
  ASSERT_EQ(log.size(), 60u);
  const double first = log.front().at("train_loss").get<double>(), final = log.back().at("train_loss").get<double>();
  EXPECT_LT(final, 0.2 * first) << "first epoch " << first << ", last " << final;
  EXPECT_TRUE(log.back().at("val").is_null());  // no validation samples: best by train loss
}

TEST(Trainer, InterruptedAndResumedRunEqualsUninterruptedBitwise) {
  for (const std::string optimizer : {"sgd", "adam"}) {
    SCOPED_TRACE(optimizer);
    TrainConfig c = testing::tiny_config();
    c.optimizer = *config::parse<config::Optimizer>(optimizer);
    c.lr = optimizer == "adam" ? 1e-3 : 0.01;
    const auto inputs = tiny_inputs();
    std::vector<torch::Tensor> straight, resumed;
    const auto a = covernet::testing::temp_dir("train_straight_" + optimizer);
    train_on(c, inputs, a, run(false), quiet(0, &straight));

    // Killed after step 5 (checkpoint of step 4 kept), resumed, killed after 3 more steps
    // (past the epoch end at step 6), resumed to the end.
    const auto b = covernet::testing::temp_dir("train_resumed_" + optimizer);
    TrainResult r = train_on(c, inputs, b, run(false), quiet(5));
    EXPECT_EQ(r.steps_done, 5);
    r = train_on(c, inputs, b, run(true), quiet(3));
    EXPECT_EQ(r.steps_done, 7);
    r = train_on(c, inputs, b, run(true), quiet(0, &resumed));
    EXPECT_EQ(r.steps_done, 18);
    expect_bitwise_equal(straight, resumed);
    const auto log_a = read_log(a), log_b = read_log(b);
    ASSERT_EQ(log_b.size(), 3u);
    for (int e = 0; e < 3; ++e) {
      EXPECT_EQ(log_a[e].at("train_loss"), log_b[e].at("train_loss"));
      EXPECT_EQ(log_a[e].at("val").at("minADE_5"), log_b[e].at("val").at("minADE_5"));
    }
    // The checkpoints hold the same weights too.
    expect_bitwise_equal(model_state_tensors(*load_checkpoint_model(a / "last.pt", testing::make_tiny_model).model),
                         model_state_tensors(*load_checkpoint_model(b / "last.pt", testing::make_tiny_model).model));
  }
}

TEST(Trainer, ACorruptNewestCheckpointFallsBackToThePrevious) {
  const TrainConfig c = testing::tiny_config();
  const auto inputs = tiny_inputs();
  std::vector<torch::Tensor> straight, resumed;
  const auto a = covernet::testing::temp_dir("train_corrupt_a");
  train_on(c, inputs, a, run(false), quiet(0, &straight));
  const auto b = covernet::testing::temp_dir("train_corrupt_b");
  train_on(c, inputs, b, run(false), quiet(5));  // checkpoints at steps 2 and 4
  std::string bytes = io::read_file(b / "last.pt");
  bytes[bytes.size() / 2] ^= 0x40;
  io::write_text_atomic(b / "last.pt", bytes);
  EXPECT_NE(error_of([&] { read_checkpoint_file(b / "last.pt"); }).find("CRC-32"), std::string::npos);
  const TrainResult r = train_on(c, inputs, b, run(true), quiet(0, &resumed));
  EXPECT_EQ(r.steps_done, 18);
  expect_bitwise_equal(straight, resumed);
}

TEST(Trainer, RefusesToOverwriteARunAndToResumeWithAnotherConfig) {
  const auto dir = covernet::testing::temp_dir("train_refuse");
  TrainConfig c = testing::tiny_config();
  c.epochs = 1;
  train_on(c, tiny_inputs(), dir, run(false), quiet());
  const std::string e = error_of([&] { train_on(c, tiny_inputs(), dir, run(false), quiet()); });
  EXPECT_NE(e.find("already holds a training run (last.pt): resume it"), std::string::npos) << e;
  EXPECT_EQ(e.find("--"), std::string::npos) << "a library message names no CLI flag: " << e;
  TrainConfig other = c;
  other.lr = 0.5;
  const std::string d = error_of([&] { train_on(other, tiny_inputs(), dir, run(true), quiet()); });
  EXPECT_NE(d.find("'optimizer.lr'"), std::string::npos) << d;
  // A finished run returns at once; more epochs extend it.
  const std::string before = io::read_file(dir / "last.pt");
  EXPECT_EQ(train_on(c, tiny_inputs(), dir, run(true), quiet()).epochs_done, 1);
  EXPECT_EQ(io::read_file(dir / "last.pt"), before);
  TrainConfig longer = c;
  longer.epochs = 2;
  EXPECT_EQ(train_on(longer, tiny_inputs(), dir, run(true), quiet()).epochs_done, 2);
  EXPECT_EQ(read_log(dir).size(), 2u);
}

// accumulation_steps splits each batch into equal micro-batches whose gradients add up:
// the tiny model (no BatchNorm) then takes the same steps as with whole batches, up to
// float rounding, for SGD and Adam.
TEST(Trainer, GradientAccumulationEqualsOneLargeBatch) {
  for (const std::string optimizer : {"sgd", "adam"}) {
    SCOPED_TRACE(optimizer);
    TrainConfig c = testing::tiny_config();
    c.optimizer = *config::parse<config::Optimizer>(optimizer);
    c.lr = optimizer == "adam" ? 1e-3 : 0.01;
    c.batch_size = 8;
    c.epochs = 2;
    const auto inputs = tiny_inputs();
    std::vector<torch::Tensor> whole, accumulated;
    train_on(c, inputs, covernet::testing::temp_dir("train_accum1_" + optimizer), run(false), quiet(0, &whole));
    TrainConfig a = c;
    a.accumulation_steps = 4;
    const auto dir = covernet::testing::temp_dir("train_accum4_" + optimizer);
    train_on(a, inputs, dir, run(false), quiet(0, &accumulated));
    ASSERT_EQ(whole.size(), accumulated.size());
    double largest = 0.0, moved = 0.0;
    torch::manual_seed(c.seed);  // the initial weights, as train_on draws them
    const auto initial = model_state_tensors(*testing::make_tiny_model(c.model));
    for (std::size_t i = 0; i < whole.size(); ++i) {
      largest = std::max(largest, (whole[i] - accumulated[i]).abs().max().item<double>());
      moved = std::max(moved, (whole[i] - initial[i]).abs().max().item<double>());
    }
    EXPECT_LT(largest, 1e-5) << "accumulated steps differ from whole batches";
    EXPECT_GT(moved, 100 * largest);  // and the weights did move: the comparison means something
    EXPECT_EQ(read_log(dir).back().at("device"), "cpu");
    TrainConfig bad = c;
    bad.accumulation_steps = 3;
    EXPECT_NE(bad.validate().find("accumulation_steps = 3: must divide batch_size = 8"), std::string::npos);
  }
}

// A step that does not fit memory_limit_gb is split into micro-batches (the same steps
// as accumulation_steps given by hand), and one that cannot fit even in micro-batches of
// one sample is refused before any training, naming the batch, raster and memory.
TEST(Trainer, AStepOverTheMemoryLimitIsSplitOrRefused) {
  TrainConfig c = testing::tiny_config();
  c.model.backbone = config::Backbone::kTiny;  // what the estimate counts (the test model is smaller still)
  c.batch_size = 8;
  c.epochs = 1;
  const auto inputs = tiny_inputs();
  const RunOptions options = run(false);
  torch::manual_seed(c.seed);
  const StepMemory step = estimate_step_memory(*testing::make_tiny_model(c.model), 0, c, torch::Device(torch::kCPU),
                                               c.batch_size, options.prefetch_batches);
  // Between what micro-batches of 4 and whole batches of 8 need.
  TrainConfig limited = c;
  limited.memory_limit_gb = (step.needed(4) + step.needed(8)) / 2.0 / kUsableFraction / 1e9;
  std::vector<torch::Tensor> split, by_hand;
  const auto dir = covernet::testing::temp_dir("train_memory_split");
  train_on(limited, inputs, dir, options, quiet(0, &split));
  EXPECT_EQ(read_log(dir).back().at("accumulation_steps"), 2);
  EXPECT_NEAR(read_log(dir).back().at("memory_estimate_gb").get<double>(), step.needed(4) / 1e9, 1e-12);
  TrainConfig explicit_steps = c;
  explicit_steps.accumulation_steps = 2;
  train_on(explicit_steps, inputs, covernet::testing::temp_dir("train_memory_by_hand"), options, quiet(0, &by_hand));
  expect_bitwise_equal(split, by_hand);

  TrainConfig tiny_limit = c;
  tiny_limit.memory_limit_gb = step.needed(1) / 2.0 / 1e9;
  const auto refused_dir = covernet::testing::temp_dir("train_memory_refused");
  const std::string e = error_of([&] { train_on(tiny_limit, inputs, refused_dir, options, quiet()); });
  EXPECT_NE(e.find("batch_size = 8 of 32 x 32 rasters, tiny on cpu: one step needs an estimated"), std::string::npos)
      << e;
  EXPECT_NE(e.find("(memory_limit_gb)"), std::string::npos) << e;
  EXPECT_NE(e.find("Even micro-batches of 1 sample need"), std::string::npos) << e;
  EXPECT_FALSE(fs::exists(refused_dir / "last.pt"));

  TrainConfig refuse = limited;
  refuse.fit_memory = config::MemoryFit::kRefuse;
  const std::string r =
      error_of([&] { train_on(refuse, inputs, covernet::testing::temp_dir("train_memory_refuse"), options, quiet()); });
  EXPECT_NE(r.find("accumulation_steps = 2 (micro-batches of 4"), std::string::npos) << r;
}

// bf16 autocast on the CPU (what a GPU run uses, testable here): it trains, the loss
// falls, and the steps are not float32's (autocast was on).
TEST(Trainer, Bf16AutocastTrainsOnTheCpu) {
  TrainConfig c = testing::tiny_config();
  c.epochs = 4;
  const auto inputs = tiny_inputs();
  std::vector<torch::Tensor> fp32, bf16;
  train_on(c, inputs, covernet::testing::temp_dir("train_fp32"), run(false), quiet(0, &fp32));
  TrainConfig b = c;
  b.mixed_precision = config::MixedPrecision::kBf16;
  const auto dir = covernet::testing::temp_dir("train_bf16");
  train_on(b, inputs, dir, run(false), quiet(0, &bf16));
  const auto log = read_log(dir);
  ASSERT_EQ(log.size(), 4u);
  EXPECT_LT(log.back().at("train_loss").get<double>(), log.front().at("train_loss").get<double>());
  double differ = 0.0;
  for (std::size_t i = 0; i < fp32.size(); ++i) {
    EXPECT_EQ(bf16[i].scalar_type(), torch::kFloat) << "weights stay float32 under autocast";
    differ = std::max(differ, (fp32[i] - bf16[i]).abs().max().item<double>());
  }
  EXPECT_GT(differ, 0.0);
  TrainConfig h = c;
  h.mixed_precision = config::MixedPrecision::kFp16;
  EXPECT_NE(error_of([&] { train_on(h, inputs, covernet::testing::temp_dir("train_fp16"), run(false), quiet()); })
                .find("fp16: needs a CUDA device"),
            std::string::npos);
}

// A run may move between devices on resume (the checkpoint loads onto the CPU, the model
// and optimiser state then move to the device); a change of precision is refused.
TEST(Trainer, ResumesUnderAnotherDeviceSpellingBitwiseButNotAnotherPrecision) {
  TrainConfig c = testing::tiny_config();
  c.device = "cpu";
  const auto inputs = tiny_inputs();
  std::vector<torch::Tensor> straight, resumed;
  train_on(c, inputs, covernet::testing::temp_dir("train_dev_straight"), run(false), quiet(0, &straight));
  const auto dir = covernet::testing::temp_dir("train_dev_resumed");
  train_on(c, inputs, dir, run(false), quiet(5));
  TrainConfig moved = c;
  moved.device = "auto";
  moved.cudnn_benchmark = true;
  TrainConfig other = c;
  other.mixed_precision = config::MixedPrecision::kBf16;
  const std::string e = error_of([&] { train_on(other, inputs, dir, run(true), quiet()); });
  EXPECT_NE(e.find("'mixed_precision'"), std::string::npos) << e;
  train_on(moved, inputs, dir, run(true), quiet(0, &resumed));
  if (!torch::cuda::is_available()) expect_bitwise_equal(straight, resumed);
}

TEST(Trainer, RejectsABatchLargerThanTheSplitAndABadWorldSplit) {
  const auto dir = covernet::testing::temp_dir("train_small");
  TrainConfig c = testing::tiny_config();
  c.batch_size = 30;
  EXPECT_NE(error_of([&] { train_on(c, tiny_inputs(), dir, run(false), quiet()); }).find("fewer than one batch"),
            std::string::npos);
  c.batch_size = 5;
  RunOptions two_ranks = run(false);
  two_ranks.distributed = DistributedEnv{0, 2, "127.0.0.1", 29500};
  EXPECT_NE(error_of([&] { train_on(c, tiny_inputs(), dir, two_ranks, quiet()); }).find("multiple of WORLD_SIZE"),
            std::string::npos);
}

}  // namespace
}  // namespace covernet::train
