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
#include "covernet/eval/evaluate.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/train/checkpoint.hpp"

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
  if (c.optimizer == "adam") {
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
    p.root.load_from(in);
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
// extended) and the thread counts (they change speed, not the arithmetic of a step on
// one thread count; documented).
json resume_identity(json config) {
  for (const char* key : {"epochs", "threads", "loader_threads"}) config.erase(key);
  return config;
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

struct Validation {
  bool done = false;
  eval::MetricsReport report;
  double min_ade_5 = 0.0;
};

Validation run_validation(const std::shared_ptr<model::TrajectoryModelImpl>& model, const TrainInputs& inputs,
                          int horizon, int batch_size) {
  Validation v;
  if (inputs.val_samples.empty()) return v;
  // A non-owning handle: the predictor must not outlive this call.
  auto handle = std::shared_ptr<model::TrajectoryModelImpl>(model.get(), [](model::TrajectoryModelImpl*) {});
  const auto predictor = make_learned_predictor(handle, inputs.render, inputs.rows, inputs.cols,
                                                static_cast<int>(predict::kMaxSubmissionModes), "validation");
  std::vector<predict::Prediction> predictions;
  eval::GroundTruthByToken truth;
  const std::size_t chunk = static_cast<std::size_t>(std::max(batch_size, 1));
  for (std::size_t i = 0; i < inputs.val_samples.size(); i += chunk) {
    const std::size_t n = std::min(chunk, inputs.val_samples.size() - i);
    auto batch = predictor->predict_batch({inputs.val_samples.data() + i, n});
    for (auto& p : batch) predictions.push_back(std::move(p));
  }
  for (const auto& s : inputs.val_samples) {
    predict::Trajectory future(s.future_global.begin(), s.future_global.begin() +
                                                            std::min<std::size_t>(horizon, s.future_global.size()));
    truth[s.token()] = {std::move(future), s.map_name};
  }
  eval::EvaluationOptions options;
  options.timesteps = static_cast<std::size_t>(horizon);
  v.report = eval::evaluate(predictions, truth, options, nullptr, "validation split");
  v.done = true;
  for (std::size_t i = 0; i < options.paper_ade_k.size(); ++i) {
    if (options.paper_ade_k[i] == 5) v.min_ade_5 = v.report.paper_min_ade_k[i];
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

}  // namespace

double learning_rate(const TrainConfig& config, int epoch) {
  double lr = config.lr;
  for (int drop : config.lr_drop_epochs) {
    if (drop <= epoch) lr *= config.lr_drop_factor;
  }
  return lr;
}

std::vector<torch::Tensor> model_state_tensors(const torch::nn::Module& model) {
  std::vector<torch::Tensor> out;
  for (const auto& p : model.named_parameters(true)) out.push_back(p.value());
  for (const auto& b : model.named_buffers(true)) out.push_back(b.value());
  return out;
}

TrainResult train_on(const TrainConfig& config, const TrainInputs& inputs, const fs::path& run_dir, bool resume,
                     const TrainHooks& hooks) {
  if (std::string problem = validate_train_config(config); !problem.empty()) throw InputError("config: " + problem);
  if (!inputs.render) throw std::invalid_argument("train_on: no raster source");
  const DistributedEnv env = hooks.distributed ? *hooks.distributed : DistributedEnv::from_environment();
  const bool main = env.is_main();
  if (config.batch_size % env.world_size != 0) {
    throw InputError("field 'batch_size' = " + std::to_string(config.batch_size) +
                     ": must be a multiple of WORLD_SIZE = " + std::to_string(env.world_size) +
                     " (the global batch is split evenly over the ranks)");
  }
  const std::size_t steps_per_epoch = inputs.train_samples.size() / static_cast<std::size_t>(config.batch_size);
  if (steps_per_epoch == 0) {
    throw InputError("training split: " + std::to_string(inputs.train_samples.size()) +
                     " samples, fewer than one batch of " + std::to_string(config.batch_size));
  }
  const int horizon = config.model.horizon_points;
  const unsigned cores = std::max(1u, std::thread::hardware_concurrency());

  std::error_code ec;
  if (main) fs::create_directories(run_dir, ec);
  std::unique_ptr<RunDirLock> lock;
  if (main) lock = std::make_unique<RunDirLock>(run_dir);
  const fs::path last_path = run_dir / "last.pt", best_path = run_dir / "best.pt", log_path = run_dir / "log.jsonl";

  torch::set_num_threads(config.threads > 0 ? config.threads : static_cast<int>(cores));
  torch::manual_seed(config.seed);
  const ModelFactory factory = inputs.make_model ? inputs.make_model : ModelFactory(model::make_model);
  std::shared_ptr<model::TrajectoryModelImpl> net = factory(config.model);
  auto optimizer = make_optimizer(config, net->parameters());

  const json config_json = to_json(config);
  RunState state;
  bool resumed = false;
  if (resume) {
    if (auto found = find_checkpoint(last_path)) {
      for (const auto& why : found->rejected) {
        std::cerr << "covernet train: passing over a damaged checkpoint: " << why << "\n";
      }
      Payload p;
      open_payload(found->payload, found->path.string(), p);
      if (const std::string d = first_difference(resume_identity(p.meta.at("config")), resume_identity(config_json));
          !d.empty()) {
        throw InputError(located(found->path.string(), "the config differs from the checkpoint's in '" + d +
                                                           "' (only epochs and thread counts may change on resume; "
                                                           "use a new RUN_DIR)"));
      }
      if (p.meta.value("world_size", 1) != env.world_size) {
        std::cerr << "covernet train: resuming a run of world size " << p.meta.value("world_size", 1) << " with "
                  << env.world_size << " (same global batch; the arithmetic of the reduction differs)\n";
      }
      load_model_weights(p, *net, found->path.string());
      try {
        torch::serialize::InputArchive optimizer_archive;
        p.root.read("optimizer", optimizer_archive);
        optimizer->load(optimizer_archive);
        torch::Tensor rng;
        p.root.read("torch_rng", rng);
        if (main) set_rng_state(rng);
      } catch (const c10::Error& e) {
        throw InputError(located(found->path.string(), std::string("optimizer state or RNG state unreadable: ") +
                                                           e.what_without_backtrace()));
      } catch (const std::exception& e) {
        throw InputError(located(found->path.string(), std::string("optimizer state or RNG state unreadable: ") +
                                                           e.what()));
      }
      state = state_from_json(p.meta.at("state"), found->path.string());
      resumed = true;
      if (hooks.show_progress && main) {
        std::cerr << "covernet train: resuming from " << found->path.string() << " at epoch " << state.epoch + 1
                  << ", step " << state.global_step << "\n";
      }
    }
  } else if (main && (fs::exists(last_path, ec) || fs::exists(fs::path(last_path).concat(".prev"), ec))) {
    throw InputError(located(run_dir.string(), "already holds a training run (last.pt); pass --resume to continue "
                                               "it, or choose an empty RUN_DIR"));
  }
  if (!main) {
    // Each rank draws its own model randomness (e.g. MTP's random tie-breaks).
    torch::manual_seed(derive_seed(config.seed, 0x72616e6b, static_cast<std::uint64_t>(env.rank) * 1000003u +
                                                                static_cast<std::uint64_t>(state.global_step)));
  }
  if (main) {
    io::write_text_atomic(run_dir / "config.json", config_json.dump(2) + "\n");
    if (resumed) io::write_text_atomic(log_path, kept_log(log_path, state.epoch));
  }

  TrainResult result;
  result.best_checkpoint = best_path;
  result.last_checkpoint = last_path;
  result.epochs_done = state.epoch;
  result.best_val_min_ade_5 = state.best_val_min_ade_5;
  result.steps_done = state.global_step;
  if (state.epoch >= config.epochs) {
    if (hooks.on_return) hooks.on_return(*net);
    return result;
  }

  Communicator comm(env);
  std::vector<torch::Tensor> params = net->parameters();
  std::vector<torch::Tensor> buffers = net->buffers();
  {
    torch::NoGradGuard no_grad;
    comm.broadcast(params, 0);  // every rank starts from rank 0's weights (as DDP does)
    comm.broadcast(buffers, 0);
  }

  auto make_meta = [&](const RunState& s) {
    return json{{"format", kCheckpointFormat}, {"config", config_json}, {"state", state_json(s)},
                {"world_size", env.world_size}};
  };
  auto save_last = [&](const RunState& s) {
    if (main) write_checkpoint_file(last_path, checkpoint_payload(*net, *optimizer, make_meta(s)), true);
  };

  LoaderOptions loader_options;
  loader_options.rows = inputs.rows;
  loader_options.cols = inputs.cols;
  loader_options.horizon_points = horizon;
  loader_options.threads = config.loader_threads > 0 ? config.loader_threads : static_cast<int>(cores);
  loader_options.prefetch_batches = hooks.prefetch_batches;

  ProgressLine progress(hooks.show_progress && main);
  const std::int64_t total_steps = static_cast<std::int64_t>(steps_per_epoch) * config.epochs;
  const auto run_start = Clock::now();
  std::int64_t steps_this_call = 0;

  for (int epoch = state.epoch; epoch < config.epochs; ++epoch) {
    const double lr = learning_rate(config, epoch);
    set_lr(*optimizer, lr);
    auto jobs = epoch_batches(inputs.train_samples.size(), config.batch_size, config.seed, epoch, true, true,
                              env.rank, env.world_size);
    jobs.erase(jobs.begin(), jobs.begin() + std::min<std::int64_t>(state.step_in_epoch, jobs.size()));
    BatchLoader loader(inputs.train_samples, inputs.render, std::move(jobs), loader_options);
    net->train();
    const auto epoch_start = Clock::now();
    double step_s = 0.0;
    std::int64_t epoch_samples = 0;
    while (auto batch = loader.next()) {
      const auto step_start = Clock::now();
      const std::int64_t n = batch->size();
      const auto images = torch::from_blob(batch->images.data(), {n, 3, inputs.rows, inputs.cols}, torch::kFloat32);
      const auto state_in = torch::from_blob(batch->state.data(), {n, kStateSize}, torch::kFloat32);
      const auto future = torch::from_blob(batch->future.data(), {n, horizon, 2}, torch::kFloat32);
      if (env.world_size > 1) {
        torch::NoGradGuard no_grad;
        comm.broadcast(buffers, 0);  // BatchNorm running statistics follow rank 0 (DDP's broadcast_buffers)
      }
      optimizer->zero_grad();
      const model::ModelOutput out = net->forward(images, state_in);
      torch::Tensor loss = net->loss(out, state_in, future);
      loss.backward();
      torch::Tensor loss_value = loss.detach().reshape({1}).to(torch::kFloat32).clone();
      if (env.world_size > 1) {
        std::vector<torch::Tensor> reduce;
        for (auto& p : params) {
          if (p.grad().defined()) reduce.push_back(p.mutable_grad());
        }
        reduce.push_back(loss_value);
        comm.allreduce_mean(reduce);
      }
      const double loss_d = loss_value.item<double>();
      if (!std::isfinite(loss_d)) {
        throw std::runtime_error("training loss is " + std::to_string(loss_d) + " at epoch " +
                                 std::to_string(epoch + 1) + ", step " + std::to_string(state.global_step + 1) +
                                 " (lr " + std::to_string(lr) + "); the weights are not updated");
      }
      optimizer->step();
      step_s += seconds_since(step_start);
      ++state.global_step;
      ++state.step_in_epoch;
      ++steps_this_call;
      state.epoch_loss_sum += loss_d;
      ++state.epoch_loss_steps;
      epoch_samples += n * env.world_size;

      const bool epoch_end = state.step_in_epoch >= static_cast<std::int64_t>(steps_per_epoch);
      const double elapsed = seconds_since(run_start);
      const double rate = steps_this_call / std::max(elapsed, 1e-9);
      const double eta = (total_steps - state.global_step) / std::max(rate, 1e-9);
      progress.update("train epoch " + std::to_string(epoch + 1) + "/" + std::to_string(config.epochs) + " step " +
                          std::to_string(state.step_in_epoch) + "/" + std::to_string(steps_per_epoch) + " loss " +
                          fixed(loss_d, 4) + " (mean " + fixed(state.epoch_loss_sum / state.epoch_loss_steps, 4) +
                          ") " + fixed(rate * config.batch_size, 1) + " samples/s ETA " + fixed(eta, 0) + " s",
                      epoch_end);
      if (!epoch_end && config.checkpoint_every_steps > 0 && state.global_step % config.checkpoint_every_steps == 0) {
        save_last(state);
      }
      if (!epoch_end && hooks.stop_after_steps > 0 && steps_this_call >= hooks.stop_after_steps) {
        result.epochs_done = state.epoch;
        result.steps_done = state.global_step;
        if (hooks.on_return) hooks.on_return(*net);
        return result;
      }
    }
    const LoaderStats loader_stats = loader.stats();

    // Epoch end: validation, best, log line, then the epoch's checkpoint (in that order,
    // so that a kill anywhere in between redoes the same work on resume).
    const double train_loss = state.epoch_loss_sum / std::max<std::int64_t>(state.epoch_loss_steps, 1);
    Validation val;
    if (main) val = run_validation(net, inputs, horizon, config.batch_size);
    net->train();
    RunState next = state;
    next.epoch = epoch + 1;
    next.step_in_epoch = 0;
    next.epoch_loss_sum = 0.0;
    next.epoch_loss_steps = 0;
    const double metric = val.done ? val.min_ade_5 : train_loss;
    const bool improved = main && metric < state.best_metric;
    if (improved) {
      next.best_metric = metric;
      next.best_epoch = epoch + 1;
      next.best_metric_name = val.done ? "val_minADE_5" : "train_loss";
      next.best_val_min_ade_5 = val.done ? val.min_ade_5 : 0.0;
      write_checkpoint_file(best_path, checkpoint_payload(*net, *optimizer, make_meta(next)), false);
    }
    if (main) {
      const double epoch_s = seconds_since(epoch_start);
      json line = {{"epoch", epoch + 1},
                   {"global_step", state.global_step},
                   {"lr", lr},
                   {"train_loss", train_loss},
                   {"train_steps", state.epoch_loss_steps},
                   {"val", validation_json(val)},
                   {"best", improved},
                   {"best_epoch", next.best_epoch},
                   {"seconds", epoch_s},
                   {"samples_per_s", epoch_samples / std::max(epoch_s, 1e-9)},
                   {"step_s", step_s},
                   {"loader_wait_s", loader_stats.wait_s},
                   {"loader_build_s", loader_stats.produce_s},
                   {"world_size", env.world_size}};
      io::write_text_atomic(log_path, kept_log(log_path, epoch) + line.dump() + "\n");
      if (hooks.show_progress) {
        std::cerr << "epoch " << epoch + 1 << ": train loss " << fixed(train_loss, 4);
        if (val.done) std::cerr << ", val minADE_5 " << fixed(val.min_ade_5, 3) << " m";
        std::cerr << ", loader waited " << fixed(loader_stats.wait_s, 2) << " s of " << fixed(epoch_s, 2) << " s"
                  << (improved ? " (best)" : "") << "\n";
      }
    }
    state = next;
    save_last(state);
    if (hooks.stop_after_steps > 0 && steps_this_call >= hooks.stop_after_steps && state.epoch < config.epochs) {
      result.epochs_done = state.epoch;
      result.best_val_min_ade_5 = state.best_val_min_ade_5;
      result.steps_done = state.global_step;
      if (hooks.on_return) hooks.on_return(*net);
      return result;
    }
  }
  result.epochs_done = state.epoch;
  result.best_val_min_ade_5 = state.best_val_min_ade_5;
  result.steps_done = state.global_step;
  if (hooks.on_return) hooks.on_return(*net);
  return result;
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

}  // namespace covernet::train
