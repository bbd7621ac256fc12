// The training loop: epochs of shuffled batches from the loader, SGD/Adam steps with the
// lr schedule, gradients averaged over ranks, validation with the evaluation module,
// atomic checksummed checkpoints and an exact resume.

#include "covernet/train/trainer.hpp"

#include <unistd.h>

#include <ATen/CPUGeneratorImpl.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <limits>
#include <sstream>
#include <thread>

#include "covernet/core/error.hpp"
#include "covernet/core/random.hpp"
#include "covernet/eval/run_predictor.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/train/checkpoint.hpp"
#include "covernet/train/device.hpp"
#include "covernet/train/init_weights.hpp"
#include "covernet/train/memory_plan.hpp"

namespace covernet::train {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;
constexpr int kCheckpointFormat = 1;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Where a run stands; all of it goes into the checkpoint's meta.
struct RunState {
  int epoch = 0;                   // epochs finished
  std::int64_t step_in_epoch = 0;  // batches of the current epoch done
  std::int64_t global_step = 0;    // optimisation steps done in all
  double epoch_loss_sum = 0.0;     // sum of step losses of the current epoch
  std::int64_t epoch_loss_steps = 0;
  double best_metric = std::numeric_limits<double>::infinity();
  int best_epoch = 0;               // 1-based, 0: none yet
  std::string best_metric_name;     // "val_minADE_5" or "train_loss"
  double best_val_min_ade_5 = 0.0;  // of best_epoch
};

json state_json(const RunState& s) {
  return {{"epoch", s.epoch},
          {"step_in_epoch", s.step_in_epoch},
          {"global_step", s.global_step},
          {"epoch_loss_sum", s.epoch_loss_sum},
          {"epoch_loss_steps", s.epoch_loss_steps},
          {"best_metric", std::isfinite(s.best_metric) ? json(s.best_metric) : json(nullptr)},
          {"best_epoch", s.best_epoch},
          {"best_metric_name", s.best_metric_name},
          {"best_val_min_ade_5", s.best_val_min_ade_5}};
}

RunState state_from_json(const json& j, const std::string& where) {
  try {
    RunState s;
    s.epoch = j.at("epoch").get<int>();
    s.step_in_epoch = j.at("step_in_epoch").get<std::int64_t>();
    s.global_step = j.at("global_step").get<std::int64_t>();
    s.epoch_loss_sum = j.at("epoch_loss_sum").get<double>();
    s.epoch_loss_steps = j.at("epoch_loss_steps").get<std::int64_t>();
    s.best_metric = j.at("best_metric").is_null() ? std::numeric_limits<double>::infinity()
                                                  : j.at("best_metric").get<double>();
    s.best_epoch = j.at("best_epoch").get<int>();
    s.best_metric_name = j.at("best_metric_name").get<std::string>();
    s.best_val_min_ade_5 = j.at("best_val_min_ade_5").get<double>();
    if (s.epoch < 0 || s.step_in_epoch < 0 || s.global_step < 0 || s.epoch_loss_steps < 0) {
      throw InputError(located(where, "checkpoint meta: state has a negative epoch or step count"));
    }
    return s;
  } catch (const json::exception& e) {
    throw InputError(located(where, std::string("checkpoint meta: ") + e.what()));
  }
}

std::unique_ptr<torch::optim::Optimizer> make_optimizer(const TrainConfig& c, std::vector<torch::Tensor> params) {
  if (c.optimizer == config::Optimizer::kAdam) {
    return std::make_unique<torch::optim::Adam>(std::move(params),
                                                torch::optim::AdamOptions(c.lr).weight_decay(c.weight_decay));
  }
  return std::make_unique<torch::optim::SGD>(
      std::move(params), torch::optim::SGDOptions(c.lr).momentum(c.momentum).weight_decay(c.weight_decay));
}

void set_lr(torch::optim::Optimizer& optimizer, double lr) {
  for (auto& group : optimizer.param_groups()) group.options().set_lr(lr);
}

torch::Tensor rng_state() {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  return gen.get_state();
}

void set_rng_state(const torch::Tensor& state) {
  auto gen = at::detail::getDefaultCPUGenerator();
  std::lock_guard<std::mutex> lock(gen.mutex());
  gen.set_state(state);
}

std::string checkpoint_payload(torch::nn::Module& model, torch::optim::Optimizer& optimizer, const json& meta) {
  torch::serialize::OutputArchive root, model_archive, optimizer_archive;
  model.save(model_archive);
  optimizer.save(optimizer_archive);
  root.write("model", model_archive);
  root.write("optimizer", optimizer_archive);
  root.write("torch_rng", rng_state());
  root.write("meta", c10::IValue(meta.dump()));
  std::ostringstream out;
  root.save_to(out);
  return std::move(out).str();
}

struct Payload {
  json meta;
  torch::serialize::InputArchive root;
};

void open_payload(const std::string& bytes, const std::string& where, Payload& p) {
  if (const std::string problem = zip_archive_problem(bytes); !problem.empty()) {
    throw InputError(located(where, "not a readable checkpoint archive: " + problem));
  }
  try {
    std::istringstream in(bytes);
    // Onto the CPU whatever device wrote it (a GPU run's checkpoint loads where there is
    // no GPU); the caller moves the model and optimiser state to its device.
    p.root.load_from(in, torch::Device(torch::kCPU));
    c10::IValue meta;
    p.root.read("meta", meta);
    if (!meta.isString()) throw InputError(located(where, "checkpoint meta is not a string"));
    p.meta = io::parse_json_text(meta.toStringRef(), where + ": checkpoint meta");
  } catch (const c10::Error& e) {
    throw InputError(located(where, std::string("not a readable checkpoint archive: ") + e.what_without_backtrace()));
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    // libtorch's readers also throw std::out_of_range ("Argument passed to at() was not in
    // the map") and friends for a damaged archive (found by the checkpoint fuzz test).
    throw InputError(located(where, std::string("not a readable checkpoint archive: ") + e.what()));
  }
  const json& m = p.meta;
  if (!m.is_object() || !m.contains("format") || !m["format"].is_number_integer() ||
      m["format"].get<std::int64_t>() != kCheckpointFormat) {
    throw InputError(located(where, "checkpoint meta: format is not " + std::to_string(kCheckpointFormat)));
  }
  // The fields the readers below take with at() and value(): of the right type here, so
  // that a hand-edited meta is an InputError and not a json::type_error.
  for (const char* key : {"config", "state"}) {
    if (!m.contains(key) || !m[key].is_object()) {
      throw InputError(located(where, std::string("checkpoint meta: '") + key + "' is missing or not an object"));
    }
  }
  if (m.contains("world_size") && !m["world_size"].is_number_integer()) {
    throw InputError(located(where, "checkpoint meta: 'world_size' is not an integer"));
  }
}

void load_model_weights(Payload& p, torch::nn::Module& model, const std::string& where) {
  try {
    torch::serialize::InputArchive archive;
    p.root.read("model", archive);
    model.load(archive);
  } catch (const c10::Error& e) {
    throw InputError(located(where, std::string("checkpoint weights do not fit the model its config makes: ") +
                                        e.what_without_backtrace()));
  } catch (const std::exception& e) {
    throw InputError(located(where, std::string("checkpoint weights unreadable: ") + e.what()));
  }
}

// The config fields that must not change on resume: all but "epochs" (a run may be
// extended), the thread counts (they change speed, not the arithmetic of a step on one
// thread count; documented), and the device and cuDNN's algorithm choice (a run moves
// between machines). A checkpoint's config is first completed with the defaults of
// fields added since it was written.
json resume_identity(const json& config, const std::string& where) {
  json full = to_json(parse_train_config(config, where + ": config"));
  for (const char* key :
       {"epochs", "threads", "loader_threads", "device", "cudnn_benchmark", "memory_limit_gb", "fit_memory"}) {
    full.erase(key);
  }
  return full;
}

std::string first_difference(const json& a, const json& b, const std::string& prefix = "") {
  if (a.is_object() && b.is_object()) {
    for (const auto& [key, value] : a.items()) {
      if (!b.contains(key)) return prefix + key;
      if (std::string d = first_difference(value, b.at(key), prefix + key + "."); !d.empty()) return d;
    }
    for (const auto& [key, value] : b.items()) {
      if (!a.contains(key)) return prefix + key;
    }
    return "";
  }
  return a == b ? "" : (prefix.empty() ? std::string("(top)") : prefix.substr(0, prefix.size() - 1));
}

// The progress line: epoch, step, loss, samples/s, ETA; rewritten in place on a terminal.
class ProgressLine {
 public:
  explicit ProgressLine(bool enabled) : enabled_(enabled), tty_(::isatty(2) == 1) {}
  void update(const std::string& text, bool force) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const double every_s = tty_ ? 0.5 : 5.0;
    if (!force && std::chrono::duration<double>(now - last_).count() < every_s) return;
    last_ = now;
    if (tty_) {
      std::cerr << "\r" << text << "\x1b[K" << (force ? "\n" : "") << std::flush;
    } else {
      std::cerr << text << "\n" << std::flush;
    }
  }

 private:
  bool enabled_, tty_;
  Clock::time_point last_{};
};

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// Validation through the one evaluation path (eval/run_predictor.hpp), as `covernet
// predict` + `covernet evaluate` would score the same agents: all modes the predictor
// keeps (25), ground truth cut to the model's horizon, no OffRoadRate.
struct Validation {
  bool done = false;
  eval::MetricsReport report;
  double min_ade_5 = 0.0;
};

Validation validate(const std::shared_ptr<model::TrajectoryModelImpl>& model, const TrainInputs& inputs,
                    int horizon, int batch_size) {
  Validation v;
  if (inputs.val_samples.empty()) return v;
  // A non-owning handle: the predictor must not outlive this call.
  auto handle = std::shared_ptr<model::TrajectoryModelImpl>(model.get(), [](model::TrajectoryModelImpl*) {});
  const auto predictor = make_learned_predictor(handle, inputs.render, inputs.rows, inputs.cols,
                                                static_cast<int>(predict::kMaxSubmissionModes), "validation");
  eval::ScoreOptions options;
  options.predict.batch_size = static_cast<std::size_t>(std::max(batch_size, 1));
  options.predict.show_progress = false;
  options.evaluation.timesteps = static_cast<std::size_t>(horizon);
  options.where = "validation split";
  v.report = eval::score_predictor(*predictor, inputs.val_samples, options).report;
  v.done = true;
  for (std::size_t i = 0; i < options.evaluation.paper_ade_k.size(); ++i) {
    if (options.evaluation.paper_ade_k[i] == 5) v.min_ade_5 = v.report.paper_min_ade_k[i];
  }
  return v;
}

json validation_json(const Validation& v) {
  if (!v.done) return nullptr;
  json j = v.report.to_json();
  j["minADE_5"] = v.min_ade_5;
  return j;
}

// log.jsonl without entries of epochs after `epochs_done` (left by a run killed after
// writing its log line but before its checkpoint), so that a resumed run writes each
// epoch's line exactly once.
std::string kept_log(const fs::path& path, int epochs_done) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return "";
  std::istringstream in(io::read_file(path));
  std::string line, kept;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    try {
      const json j = json::parse(line);
      if (j.value("epoch", 0) <= epochs_done) kept += line + "\n";
    } catch (const json::exception&) {
      // A torn last line cannot happen (the log is rewritten atomically); drop it anyway.
    }
  }
  return kept;
}

// One call of train_on: what its steps share.
struct Run {
  Run(const TrainConfig& c, const TrainInputs& i, const RunOptions& o, const TrainTestHooks& h)
      : config(c), inputs(i), options(o), hooks(h) {}
  const TrainConfig& config;
  const TrainInputs& inputs;
  const RunOptions& options;
  const TrainTestHooks& hooks;
  bool main = true;
  std::size_t steps_per_epoch = 0;
  int horizon = 0;
  fs::path last_path, best_path, log_path;
  json config_json;
  std::shared_ptr<model::TrajectoryModelImpl> net;
  std::unique_ptr<torch::optim::Optimizer> optimizer;
  torch::Device device{torch::kCPU};
  LossScaler scaler;  // fp16 only
  MemoryPlan memory;  // the step's micro-batches: memory.accumulation_steps of memory.micro_batch
  RunState state;
  std::int64_t steps_this_call = 0;
  Clock::time_point start = Clock::now();

  const DistributedEnv& env() const { return options.distributed; }
  json meta(const RunState& s) const {
    return json{{"format", kCheckpointFormat}, {"config", config_json}, {"state", state_json(s)},
                {"world_size", env().world_size}};
  }
  void save_last(const RunState& s) {
    if (main) write_checkpoint_file(last_path, checkpoint_payload(*net, *optimizer, meta(s)), {.keep_previous = true});
  }
  bool stop_requested() const { return hooks.stop_after_steps > 0 && steps_this_call >= hooks.stop_after_steps; }
  TrainResult result() const {
    TrainResult r;
    r.best_checkpoint = best_path;
    r.last_checkpoint = last_path;
    r.epochs_done = state.epoch;
    r.best_val_min_ade_5 = state.best_val_min_ade_5;
    r.steps_done = state.global_step;
    return r;
  }
  TrainResult finish() const {
    if (hooks.on_return) hooks.on_return(*net);
    return result();
  }
};

// The checks that need the inputs and the process group, not only the config.
std::size_t check_run(const TrainConfig& config, const TrainInputs& inputs, const RunOptions& options) {
  if (std::string problem = config.validate_optimisation(); !problem.empty()) throw InputError("config: " + problem);
  if (config.model.horizon_points < 1) throw InputError("config: model.horizon_points must be >= 1");
  if (std::string problem = options.validate(); !problem.empty()) throw InputError("RunOptions." + problem);
  if (!inputs.render) throw std::invalid_argument("train_on: no raster source");
  if (config.augmentation.history_dropout > 0.0 && !inputs.render_without_history) {
    throw std::invalid_argument("train_on: augmentation.history_dropout > 0 and no raster source without history");
  }
  const int world_size = options.distributed.world_size;
  if (config.batch_size % world_size != 0) {
    throw InputError("batch_size = " + std::to_string(config.batch_size) + ": must be a multiple of WORLD_SIZE = " +
                     std::to_string(world_size) + " (the global batch is split evenly over the ranks)");
  }
  if ((config.batch_size / world_size) % config.accumulation_steps != 0) {
    throw InputError("accumulation_steps = " + std::to_string(config.accumulation_steps) +
                     ": must divide each rank's batch of " + std::to_string(config.batch_size / world_size) +
                     " (batch_size / WORLD_SIZE) into equal micro-batches");
  }
  const std::size_t steps = inputs.train_samples.size() / static_cast<std::size_t>(config.batch_size);
  if (steps == 0) {
    throw InputError("training split: " + std::to_string(inputs.train_samples.size()) +
                     " samples, fewer than one batch of " + std::to_string(config.batch_size));
  }
  return steps;
}

// The model on the run's device, in its memory format.
void place_model(Run& run) {
  run.net->to(run.device);
  if (run.config.channels_last) to_channels_last(*run.net);
}

// fc2's outputs (the set size, or MTP's modes x (2T + 1)): the head's share of the
// activations; 0 for a model without fc2.
std::int64_t head_outputs(const torch::nn::Module& net) {
  for (const auto& p : net.named_parameters(/*recurse=*/true)) {
    if (p.key() == "fc2.bias") return p.value().numel();
  }
  return 0;
}

// Whether the step fits the device's memory, in how many micro-batches (memory_plan.hpp).
void plan_step_memory(Run& run, const AvailableMemory& available) {
  const TrainConfig& c = run.config;
  const int rank_batch = c.batch_size / run.env().world_size;
  const StepMemory step =
      estimate_step_memory(*run.net, head_outputs(*run.net), c, run.device, rank_batch, run.options.prefetch_batches);
  const std::string what = "batch_size = " + std::to_string(c.batch_size) +
                           (run.env().world_size > 1 ? " (" + std::to_string(rank_batch) + " per rank)" : "") +
                           " of " + std::to_string(c.model.input_rows) + " x " + std::to_string(c.model.input_cols) +
                           " rasters, " + std::string(config::name(c.model.backbone)) + " on " + run.device.str();
  run.memory = plan_memory(step, rank_batch, c.accumulation_steps, available, c.fit_memory, what);
  if (run.options.show_progress && run.main) std::cerr << "covernet train: memory: " << run.memory.summary << "\n";
}

// Model, optimizer and run state from RUN_DIR's newest good checkpoint. False when there
// is none (a fresh run).
bool resume_from_checkpoint(Run& run) {
  auto found = find_checkpoint(run.last_path);
  if (!found) return false;
  for (const auto& why : found->rejected) std::cerr << "covernet train: passing over a damaged checkpoint: " << why << "\n";
  const std::string where = found->path.string();
  Payload p;
  open_payload(found->payload, where, p);
  if (const std::string d =
          first_difference(resume_identity(p.meta.at("config"), where), resume_identity(run.config_json, "this run"));
      !d.empty()) {
    throw InputError(located(where, "the config differs from the checkpoint's in '" + d +
                                        "' (only epochs, thread counts, device, cudnn_benchmark, memory_limit_gb and "
                                        "fit_memory may change on resume; use a new RUN_DIR)"));
  }
  if (p.meta.value("world_size", 1) != run.env().world_size) {
    std::cerr << "covernet train: resuming a run of world size " << p.meta.value("world_size", 1) << " with "
              << run.env().world_size << " (same global batch; the arithmetic of the reduction differs)\n";
  }
  load_model_weights(p, *run.net, where);
  place_model(run);  // the weights were read onto the CPU
  try {
    torch::serialize::InputArchive optimizer_archive;
    p.root.read("optimizer", optimizer_archive);
    run.optimizer->load(optimizer_archive);
    move_optimizer_state(*run.optimizer, run.device);
    torch::Tensor rng;
    p.root.read("torch_rng", rng);
    if (run.main) set_rng_state(rng);
  } catch (const c10::Error& e) {
    throw InputError(located(where, std::string("optimizer state or RNG state unreadable: ") + e.what_without_backtrace()));
  } catch (const std::exception& e) {
    throw InputError(located(where, std::string("optimizer state or RNG state unreadable: ") + e.what()));
  }
  run.state = state_from_json(p.meta.at("state"), where);
  if (run.options.show_progress && run.main) {
    std::cerr << "covernet train: resuming from " << where << " at epoch " << run.state.epoch + 1 << ", step "
              << run.state.global_step << "\n";
  }
  return true;
}

// A fresh run's weights from init.checkpoint (init_weights.hpp), said on stderr and in
// RUN_DIR/init.json.
void init_model(Run& run, const fs::path& run_dir) {
  InitReport report = load_init_weights(*run.net, run.config.model, run.config.init);
  if (!run.config.init.freeze.empty()) {
    std::int64_t frozen = 0, elements = 0;
    for (const auto& p : run.net->parameters()) {
      if (!p.requires_grad()) elements += p.numel(), ++frozen;
    }
    std::string prefixes;
    for (const std::string& f : run.config.init.freeze) prefixes += (prefixes.empty() ? "" : ", ") + f;
    report.lines.push_back("covernet train: init: frozen " + prefixes + ": " + std::to_string(frozen) +
                           " parameters (" + std::to_string(elements) +
                           " weights) not trained, BatchNorm layers under them kept in eval mode");
  }
  if (!run.main) return;
  if (run.options.show_progress) {
    for (const std::string& line : report.lines) std::cerr << line << "\n";
  }
  io::write_text_atomic(run_dir / "init.json", report.to_json().dump(2) + "\n");
}

// The model (seeded from the config: a run's initial weights are a function of its
// config), its optimizer, and the state to start from: a checkpoint's with resume, a
// fresh one otherwise (refused when RUN_DIR already holds a run).
void start_run(Run& run, const fs::path& run_dir) {
  torch::manual_seed(run.config.seed);
  run.device = resolve_device(run.config.device, "device", run.env().local_rank);
  check_speed_options(run.config.mixed_precision, run.device);
  set_cudnn_benchmark(run.config.cudnn_benchmark);
  // Measured before the model exists, so that its weights are counted once (in the plan).
  const AvailableMemory available = run.config.memory_limit_gb > 0.0
                                        ? AvailableMemory{run.config.memory_limit_gb * 1e9, "memory_limit_gb"}
                                        : available_memory(run.device);
  const ModelFactory factory = run.inputs.make_model ? run.inputs.make_model : ModelFactory(model::make_model);
  run.net = factory(run.config.model);  // initialised on the CPU: the same weights on every device
  plan_step_memory(run, available);
  place_model(run);
  // Frozen parameters (init.freeze) are left out of the optimiser, fresh run or resumed.
  run.optimizer = make_optimizer(run.config, run.config.init.freeze.empty()
                                                 ? run.net->parameters()
                                                 : freeze_parameters(*run.net, run.config.init));
  bool resumed = false;
  std::error_code ec;
  if (run.options.resume) {
    resumed = resume_from_checkpoint(run);
  } else if (run.main && (fs::exists(run.last_path, ec) || fs::exists(fs::path(run.last_path).concat(".prev"), ec))) {
    throw InputError(located(run_dir.string(), "already holds a training run (last.pt): resume it, or choose an "
                                               "empty RUN_DIR"));
  }
  // A fresh run only: a resumed one has its own weights, which init must not overwrite.
  if (!resumed && run.config.init.enabled()) init_model(run, run_dir);
  if (!run.main) {
    // Each rank draws its own model randomness (e.g. MTP's random tie-breaks).
    torch::manual_seed(derive_seed(run.config.seed, 0x72616e6b,
                                   static_cast<std::uint64_t>(run.env().rank) * 1000003u +
                                       static_cast<std::uint64_t>(run.state.global_step)));
  }
  if (run.main) {
    io::write_text_atomic(run_dir / "config.json", run.config_json.dump(2) + "\n");
    if (resumed) io::write_text_atomic(run.log_path, kept_log(run.log_path, run.state.epoch));
  }
}

// What one epoch's batches did.
struct EpochWork {
  double lr = 0.0;
  double step_s = 0.0;
  std::int64_t samples = 0;
  LoaderStats loader;
  bool stopped = false;  // the test hook stopped it mid-epoch
};

// One optimisation step on `batch`, in accumulation_steps equal micro-batches whose
// gradients add up (each loss divided by their number); returns the loss averaged over
// ranks.
double train_step(Run& run, Communicator& comm, Batch& batch, int epoch, double lr) {
  const std::int64_t n = batch.size();
  const TrainInputs& in = run.inputs;
  const TrainConfig& c = run.config;
  torch::Tensor images = to_device(torch::from_blob(batch.images.data(), {n, 3, in.rows, in.cols}, torch::kFloat32),
                                   run.device);
  if (c.channels_last) images = images.contiguous(torch::MemoryFormat::ChannelsLast);
  const torch::Tensor state_in =
      to_device(torch::from_blob(batch.state.data(), {n, kStateSize}, torch::kFloat32), run.device);
  const torch::Tensor future =
      to_device(torch::from_blob(batch.future.data(), {n, run.horizon, 2}, torch::kFloat32), run.device);
  std::vector<torch::Tensor> buffers = run.net->buffers();
  if (run.env().world_size > 1) {
    torch::NoGradGuard no_grad;
    comm.broadcast(buffers, 0);  // BatchNorm running statistics follow rank 0 (DDP's broadcast_buffers)
  }
  run.optimizer->zero_grad();
  const bool fp16 = c.mixed_precision == config::MixedPrecision::kFp16;
  const std::int64_t parts = run.memory.accumulation_steps, micro = n / parts;
  torch::Tensor loss_value = torch::zeros({1}, torch::TensorOptions().dtype(torch::kFloat32).device(run.device));
  for (std::int64_t k = 0; k < parts; ++k) {
    const auto part = [&](const torch::Tensor& t) { return parts == 1 ? t : t.narrow(0, k * micro, micro); };
    torch::Tensor loss;
    {
      AutocastScope autocast(run.device, c.mixed_precision);
      const model::ModelOutput out = run.net->forward(part(images), part(state_in));
      loss = run.net->loss(out, part(state_in), part(future));
    }
    loss = loss.to(torch::kFloat32);
    if (parts > 1) loss = loss / static_cast<double>(parts);
    (fp16 ? loss * run.scaler.scale() : loss).backward();
    loss_value += loss.detach().reshape({1});
  }
  loss_value = loss_value.to(torch::kCPU);
  if (run.env().world_size > 1) {
    std::vector<torch::Tensor> reduce;
    for (auto& p : run.net->parameters()) {
      if (p.grad().defined()) reduce.push_back(p.mutable_grad());
    }
    reduce.push_back(loss_value);
    comm.allreduce_mean(reduce);
  }
  const double loss_d = loss_value.item<double>();
  if (!std::isfinite(loss_d)) {
    const long long step = run.state.global_step + 1;
    throw TrainingFailure("the loss is " + std::to_string(loss_d) + " at epoch " + std::to_string(epoch + 1) +
                              ", step " + std::to_string(step) + " (lr " + std::to_string(lr) +
                              "); the weights are not updated. Lower optimizer.lr, or check the data",
                          epoch + 1, step, lr);
  }
  if (fp16) {
    // fp16 gradients that overflowed: skip this step and lower the scale (GradScaler).
    const bool finite = run.scaler.unscale(run.net->parameters());
    if (finite) run.optimizer->step();
    run.scaler.update(finite);
  } else {
    run.optimizer->step();
  }
  return loss_d;
}

// The epoch's batches (from where a resumed epoch stopped), with the progress line and
// the mid-epoch checkpoints.
EpochWork train_epoch(Run& run, Communicator& comm, ProgressLine& progress, const LoaderOptions& loader_options,
                      int epoch) {
  const TrainConfig& c = run.config;
  EpochWork work;
  work.lr = learning_rate(c, epoch);
  set_lr(*run.optimizer, work.lr);
  auto jobs = epoch_batches(run.inputs.train_samples.size(), c.batch_size, c.seed, epoch,
                            {.shuffle = true, .drop_last = true, .rank = run.env().rank,
                             .world_size = run.env().world_size});
  jobs.erase(jobs.begin(), jobs.begin() + std::min<std::int64_t>(run.state.step_in_epoch, jobs.size()));
  LoaderOptions epoch_options = loader_options;
  epoch_options.augmentation.epoch = epoch;  // the draws are a function of (seed, epoch, sample)
  BatchLoader loader(run.inputs.train_samples, run.inputs.render, std::move(jobs), epoch_options);
  run.net->train();
  keep_frozen_batchnorm_in_eval(*run.net, run.config.init);
  const std::int64_t total_steps = static_cast<std::int64_t>(run.steps_per_epoch) * c.epochs;
  while (auto batch = loader.next()) {
    const auto step_start = Clock::now();
    const double loss = train_step(run, comm, *batch, epoch, work.lr);
    work.step_s += seconds_since(step_start);
    RunState& s = run.state;
    ++s.global_step;
    ++s.step_in_epoch;
    ++run.steps_this_call;
    s.epoch_loss_sum += loss;
    ++s.epoch_loss_steps;
    work.samples += batch->size() * run.env().world_size;

    const bool epoch_end = s.step_in_epoch >= static_cast<std::int64_t>(run.steps_per_epoch);
    const double rate = run.steps_this_call / std::max(seconds_since(run.start), 1e-9);
    const double eta = (total_steps - s.global_step) / std::max(rate, 1e-9);
    progress.update("train epoch " + std::to_string(epoch + 1) + "/" + std::to_string(c.epochs) + " step " +
                        std::to_string(s.step_in_epoch) + "/" + std::to_string(run.steps_per_epoch) + " loss " +
                        fixed(loss, 4) + " (mean " + fixed(s.epoch_loss_sum / s.epoch_loss_steps, 4) + ") " +
                        fixed(rate * c.batch_size, 1) + " samples/s ETA " + fixed(eta, 0) + " s",
                    epoch_end);
    if (!epoch_end && c.checkpoint_every_steps > 0 && s.global_step % c.checkpoint_every_steps == 0) {
      run.save_last(s);
    }
    if (!epoch_end && run.stop_requested()) {
      work.stopped = true;
      return work;
    }
  }
  work.loader = loader.stats();
  return work;
}

// Epoch end: validation, best, log line, then the epoch's checkpoint (in that order, so
// that a kill anywhere in between redoes the same work on resume).
void finish_epoch(Run& run, const EpochWork& work, int epoch, Clock::time_point epoch_start) {
  const RunState& state = run.state;
  const double train_loss = state.epoch_loss_sum / std::max<std::int64_t>(state.epoch_loss_steps, 1);
  Validation val;
  if (run.main) val = validate(run.net, run.inputs, run.horizon, run.config.batch_size);
  run.net->train();
  keep_frozen_batchnorm_in_eval(*run.net, run.config.init);
  RunState next = state;
  next.epoch = epoch + 1;
  next.step_in_epoch = 0;
  next.epoch_loss_sum = 0.0;
  next.epoch_loss_steps = 0;
  const double metric = val.done ? val.min_ade_5 : train_loss;
  const bool improved = run.main && metric < state.best_metric;
  if (improved) {
    next.best_metric = metric;
    next.best_epoch = epoch + 1;
    next.best_metric_name = val.done ? "val_minADE_5" : "train_loss";
    next.best_val_min_ade_5 = val.done ? val.min_ade_5 : 0.0;
    write_checkpoint_file(run.best_path, checkpoint_payload(*run.net, *run.optimizer, run.meta(next)),
                          {.keep_previous = false});
  }
  if (run.main) {
    const double epoch_s = seconds_since(epoch_start);
    const json line = {{"epoch", epoch + 1},
                       {"global_step", state.global_step},
                       {"lr", work.lr},
                       {"train_loss", train_loss},
                       {"train_steps", state.epoch_loss_steps},
                       {"val", validation_json(val)},
                       {"best", improved},
                       {"best_epoch", next.best_epoch},
                       {"seconds", epoch_s},
                       {"samples_per_s", work.samples / std::max(epoch_s, 1e-9)},
                       {"step_s", work.step_s},
                       {"loader_wait_s", work.loader.wait_s},
                       {"loader_build_s", work.loader.produce_s},
                       {"world_size", run.env().world_size},
                       {"process_group", run.env().world_size > 1 ? Communicator::backend_for(run.device) : "none"},
                       {"device", run.device.str()},
                       {"accumulation_steps", run.memory.accumulation_steps},
                       {"memory_estimate_gb", run.memory.needed_bytes / 1e9}};
    io::write_text_atomic(run.log_path, kept_log(run.log_path, epoch) + line.dump() + "\n");
    if (run.options.show_progress) {
      std::cerr << "epoch " << epoch + 1 << ": train loss " << fixed(train_loss, 4);
      if (val.done) std::cerr << ", val minADE_5 " << fixed(val.min_ade_5, 3) << " m";
      std::cerr << ", loader waited " << fixed(work.loader.wait_s, 2) << " s of " << fixed(epoch_s, 2) << " s"
                << (improved ? " (best)" : "") << "\n";
    }
  }
  run.state = next;
  run.save_last(run.state);
}

}  // namespace

std::string RunOptions::validate() const {
  if (std::string problem = distributed.validate(); !problem.empty()) return "distributed." + problem;
  if (prefetch_batches < 1) return "prefetch_batches = " + std::to_string(prefetch_batches) + ": must be >= 1";
  return "";
}

void set_compute_threads(int threads) {
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  torch::set_num_threads(threads > 0 ? threads : static_cast<int>(cores));
}

std::vector<torch::Tensor> model_state_tensors(const torch::nn::Module& model) {
  std::vector<torch::Tensor> out;
  for (const auto& p : model.named_parameters(true)) out.push_back(p.value());
  for (const auto& b : model.named_buffers(true)) out.push_back(b.value());
  return out;
}

TrainResult train_on(const TrainConfig& config, const TrainInputs& inputs, const fs::path& run_dir,
                     const RunOptions& options, const TrainTestHooks& hooks) {
  Run run(config, inputs, options, hooks);
  run.steps_per_epoch = check_run(config, inputs, options);
  run.main = options.distributed.is_main();
  run.horizon = config.model.horizon_points;
  run.last_path = run_dir / "last.pt";
  run.best_path = run_dir / "best.pt";
  run.log_path = run_dir / "log.jsonl";
  run.config_json = to_json(config);
  std::error_code ec;
  if (run.main) fs::create_directories(run_dir, ec);
  std::unique_ptr<RunDirLock> lock;
  if (run.main) lock = std::make_unique<RunDirLock>(run_dir);
  start_run(run, run_dir);
  if (run.state.epoch >= config.epochs) return run.finish();

  Communicator comm(options.distributed, run.device);
  {
    torch::NoGradGuard no_grad;
    std::vector<torch::Tensor> params = run.net->parameters(), buffers = run.net->buffers();
    comm.broadcast(params, 0);  // every rank starts from rank 0's weights (as DDP does)
    comm.broadcast(buffers, 0);
  }
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
  LoaderOptions loader_options;
  loader_options.rows = inputs.rows;
  loader_options.cols = inputs.cols;
  loader_options.horizon_points = run.horizon;
  loader_options.threads = config.loader_threads > 0 ? config.loader_threads : static_cast<int>(cores);
  loader_options.prefetch_batches = options.prefetch_batches;
  // The fitted split's loader only: validation renders through the learned Predictor.
  loader_options.augmentation = {.options = config.augmentation, .seed = config.seed, .epoch = 0,
                                 .raster = raster_geometry(config.raster),
                                 .render_without_history = inputs.render_without_history};
  ProgressLine progress(options.show_progress && run.main);
  run.start = Clock::now();
  for (int epoch = run.state.epoch; epoch < config.epochs; ++epoch) {
    const auto epoch_start = Clock::now();
    const EpochWork work = train_epoch(run, comm, progress, loader_options, epoch);
    if (work.stopped) return run.finish();
    finish_epoch(run, work, epoch, epoch_start);
    if (run.stop_requested() && run.state.epoch < config.epochs) return run.finish();
  }
  return run.finish();
}

LoadedModel load_checkpoint_model(const fs::path& checkpoint, const ModelFactory& make_model) {
  const std::string where = checkpoint.string();
  Payload p;
  open_payload(read_checkpoint_file(checkpoint), where, p);
  LoadedModel loaded;
  loaded.meta = p.meta;
  loaded.config = parse_train_config(p.meta.at("config"), where + ": config");
  const ModelFactory factory = make_model ? make_model : ModelFactory(model::make_model);
  loaded.model = factory(loaded.config.model);
  load_model_weights(p, *loaded.model, where);
  loaded.model->eval();
  return loaded;
}

namespace {

// The tensors of a Module::save archive: its own parameters and buffers under their
// names, each child's under "<child>." (the names named_parameters gives).
void collect_tensors(torch::serialize::InputArchive& archive, const std::string& prefix,
                     std::vector<std::pair<std::string, torch::Tensor>>& out) {
  for (const std::string& key : archive.keys()) {
    torch::Tensor t;
    if (archive.try_read(key, t)) {
      out.emplace_back(prefix + key, t);
      continue;
    }
    torch::serialize::InputArchive child;
    if (archive.try_read(key, child)) collect_tensors(child, prefix + key + ".", out);
  }
}

}  // namespace

CheckpointTensors read_checkpoint_tensors(const fs::path& checkpoint) {
  const std::string where = checkpoint.string();
  Payload p;
  open_payload(read_checkpoint_file(checkpoint), where, p);
  CheckpointTensors out;
  out.meta = p.meta;
  try {
    torch::serialize::InputArchive archive;
    p.root.read("model", archive);
    collect_tensors(archive, "", out.tensors);
  } catch (const c10::Error& e) {
    throw InputError(located(where, std::string("checkpoint weights unreadable: ") + e.what_without_backtrace()));
  }
  return out;
}

}  // namespace covernet::train
