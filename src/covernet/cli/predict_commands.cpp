// `covernet predict` and `covernet evaluate`: the physics baselines over a nuScenes split
// into the challenge's submission JSON, and the devkit's and the paper's metrics of a
// submission. Flags map onto covernet::predict / covernet::eval calls; the data come
// from covernet::data::nuscenes; the last stdout line is a JSON summary.

#include <chrono>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/core/even_spread.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/data/nuscenes/map_expansion.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/eval/on_road_first.hpp"
#include "covernet/eval/run_predictor.hpp"
#include "covernet/predict/physics.hpp"
#include "covernet/predict/submission.hpp"
#ifdef COVERNET_CLI_TRAIN
#include "covernet/train/train.hpp"
#endif

namespace covernet::cli {

namespace {

namespace ns = covernet::data::nuscenes;
using nlohmann::json;

struct PredictArgs {
  std::string dataroot, version = "v1.0-mini", split, model, out;
  std::string device = "auto";  // learned models: where the model runs
  int top = 25;                 // learned models: modes kept per prediction
  int max_agents = 0;           // 0: every agent of the split; else that many, spread evenly
  bool on_road_first = false;   // condition the modes on the drivable area (eval/on_road_first.hpp)
  bool quiet = false;
};

struct EvaluateArgs {
  std::string dataroot, version = "v1.0-mini", predictions, out;
  bool no_off_road = false, quiet = false;
};

ns::Tables load_tables(const std::string& dataroot, const std::string& version, bool quiet) {
  ns::LoadOptions options;
  options.show_progress = !quiet;
  return ns::Tables::load(dataroot, version, options);
}

// --model names a learned checkpoint (RUN_DIR/best.pt) rather than a baseline.
bool is_checkpoint(const std::string& model) {
  std::error_code ec;
  return std::filesystem::path(model).extension() == ".pt" || std::filesystem::is_regular_file(model, ec);
}

int run_predict(const PredictArgs& a) {
  check_output_path(a.out, "--out");
  const bool learned = is_checkpoint(a.model);
#ifndef COVERNET_CLI_TRAIN
  if (learned) {
    throw InputError("--model " + a.model + ": a learned checkpoint, but this covernet was built without libtorch");
  }
#endif
  if (a.max_agents < 0) throw InputError("--max-agents " + std::to_string(a.max_agents) + ": must be >= 0 (0: all)");
  if (learned && (a.top < 1 || static_cast<std::size_t>(a.top) > predict::kMaxSubmissionModes)) {
    throw InputError("--top " + std::to_string(a.top) + ": must be in [1, 25] (the submission's limit)");
  }
  const auto start = std::chrono::steady_clock::now();
  std::unique_ptr<predict::Predictor> predictor;
  if (!learned) predictor = predict::make_physics_predictor(a.model);
  const ns::Tables tables = load_tables(a.dataroot, a.version, a.quiet);
#ifdef COVERNET_CLI_TRAIN
  // With --on-road-first every mode reaches the drivable-area test; --top is kept after it.
  if (learned) {
    predictor =
        train::load_predictor(a.model, tables, eval::modes_before_on_road_ranking(a.on_road_first, a.top), a.device);
  }
#endif
  eval::DrivableAreaCache areas(a.dataroot, "leave out --on-road-first");
  predictor = eval::with_on_road_ranking(std::move(predictor), a.on_road_first, a.top, areas.lookup());
  const ns::PredictHelper helper(tables);
  const ns::PredictionSplit split = ns::load_prediction_split(a.dataroot, a.split);
  // Every agent of the split (the challenge's splits hold only agents with a full future),
  // or --max-agents of them spread evenly over its scenes.
  const std::vector<std::string> tokens = even_spread(split.tokens, static_cast<std::size_t>(a.max_agents));
  std::vector<data::AgentSample> samples;
  samples.reserve(tokens.size());
  for (const std::string& token : tokens) samples.push_back(helper.agent_sample(token));
  eval::PredictOptions po;
  po.batch_size = learned ? 16 : 1;  // learned models batch their rasters
  po.label = "predict " + a.model;
  po.show_progress = !a.quiet;
  const std::vector<predict::Prediction> predictions = eval::predict_samples(*predictor, samples, po);
  predict::write_submission(a.out, predictions);
  print_summary({{"command", "predict"},
                 {"model", a.model},
                 {"split", a.split},
                 {"n", predictions.size()},
                 {"on_road_first", a.on_road_first},
                 {"out", a.out},
                 {"seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count()}});
  return 0;
}

int run_evaluate(const EvaluateArgs& a) {
  check_output_path(a.out, "--out");
  const auto start = std::chrono::steady_clock::now();
  const auto predictions = predict::read_submission(a.predictions);
  const ns::Tables tables = load_tables(a.dataroot, a.version, a.quiet);
  const ns::PredictHelper helper(tables);
  // The agent of every predicted token: its ground truth, as compute_metrics asks the
  // helper for it.
  std::vector<data::AgentSample> samples;
  samples.reserve(predictions.size());
  {
    Progress progress("ground truth", predictions.size(), !a.quiet);
    for (std::size_t i = 0; i < predictions.size(); ++i) {
      const std::string token = predictions[i].token();
      try {
        samples.push_back(helper.agent_sample(token));
      } catch (const InputError& e) {
        throw InputError(located(a.predictions, "record " + std::to_string(i) + ": unknown token: " + e.what()));
      }
      progress.update(i + 1);
    }
  }
  const eval::GroundTruthByToken truth = eval::ground_truth_of(samples, 0);
  eval::DrivableAreaCache areas(a.dataroot, "use --no-off-road");
  const eval::DrivableAreaLookup lookup = a.no_off_road ? nullptr : areas.lookup();
  const eval::MetricsReport report = eval::evaluate(predictions, truth, {}, lookup, a.predictions);
  eval::write_metrics(a.out, report);
  json summary = report.to_json();
  summary["command"] = "evaluate";
  summary["out"] = a.out;
  summary["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  print_summary(summary);
  return 0;
}

}  // namespace

void add_predict_commands(CLI::App& app, Action& action) {
  {
    auto args = std::make_shared<PredictArgs>();
    CLI::App* c = app.add_subcommand("predict", "Predictions of a baseline or a learned checkpoint for a split, as a submission JSON");
    c->add_option("--dataroot", args->dataroot, "nuScenes dataroot (holds VERSION/ and maps/)")->required();
    c->add_option("--version", args->version, "Table version folder, e.g. v1.0-mini, v1.0-trainval")
        ->capture_default_str();
    c->add_option("--split", args->split, "mini_train | mini_val | train | train_val | val | a splits.json name")
        ->required();
    c->add_option("--model", args->model,
                  "constant_velocity_heading | physics_oracle | a learned checkpoint (RUN_DIR/best.pt)")
        ->required();
    c->add_option("--top", args->top, "Learned models: the most probable modes kept (<= 25)")->capture_default_str();
    c->add_option("--max-agents", args->max_agents,
                  "At most this many agents of the split, spread evenly over it (0: all)")
        ->capture_default_str();
    c->add_flag("--on-road-first", args->on_road_first,
                "Condition the modes on the map's drivable area: off-road modes get probability 0 and rank last "
                "(needs maps/expansion; not in the paper)");
    c->add_option("--device", args->device, "Learned models: auto | cpu | cuda | cuda:N (auto: CUDA when available)")
        ->capture_default_str();
    c->add_option("--out", args->out, "Output submission JSON")->required();
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_predict(*args); }; });
  }
  {
    auto args = std::make_shared<EvaluateArgs>();
    CLI::App* c = app.add_subcommand("evaluate", "The devkit's and the paper's metrics of a submission JSON");
    c->add_option("--dataroot", args->dataroot, "nuScenes dataroot (holds VERSION/ and maps/)")->required();
    c->add_option("--version", args->version, "Table version folder, e.g. v1.0-mini, v1.0-trainval")
        ->capture_default_str();
    c->add_option("--predictions", args->predictions, "Submission JSON to evaluate")->required();
    c->add_option("--out", args->out, "Output METRICS.json")->required();
    c->add_flag("--no-off-road", args->no_off_road, "Skip OffRoadRate (no map expansion needed)");
    c->add_flag("--quiet", args->quiet, "No progress on stderr");
    c->callback([&action, args] { action = [args] { return run_evaluate(*args); }; });
  }
}

}  // namespace covernet::cli
