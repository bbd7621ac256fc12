// `covernet nuscenes {info, helper, futures}`: the nuScenes data layer on the command
// line. Flags map onto covernet::data::nuscenes calls; the last stdout line is a JSON
// summary; progress goes to stderr.

#include <chrono>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/core/progress.hpp"
#include "covernet/data/nuscenes/futures.hpp"
#include "covernet/data/nuscenes/helper_json.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/io/npy.hpp"

namespace covernet::cli {

namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using nlohmann::json;

struct DatasetArgs {
  std::string dataroot, version = "v1.0-mini";
  bool quiet = false;
};

double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

ns::Tables load_tables(const DatasetArgs& a) {
  ns::LoadOptions options;
  options.show_progress = !a.quiet;
  return ns::Tables::load(a.dataroot, a.version, options);
}

int run_info(const DatasetArgs& a) {
  const auto start = std::chrono::steady_clock::now();
  const ns::Tables t = load_tables(a);
  const double load_s = seconds_since(start);
  std::set<std::string> maps;
  for (const auto& log : t.log) maps.insert(log.location);
  json summary = {{"dataroot", a.dataroot},
                  {"version", a.version},
                  {"scenes", t.scene.size()},
                  {"samples", t.sample.size()},
                  {"sample_annotations", t.sample_annotation.size()},
                  {"instances", t.instance.size()},
                  {"categories", t.category.size()},
                  {"logs", t.log.size()},
                  {"maps", maps},
                  {"load_seconds", load_s}};
  if (fs::exists(fs::path(a.dataroot) / "maps/prediction/prediction_scenes.json")) {
    json splits = json::object();
    for (const std::string& name : ns::available_split_names(a.dataroot)) {
      splits[name] = ns::load_prediction_split(a.dataroot, name).tokens.size();
    }
    summary["split_tokens"] = splits;
  }
  print_summary(summary);
  return 0;
}

// The tokens to process: the split's, or those of --tokens (each must be in the split).
std::vector<std::string> selected_tokens(const ns::PredictionSplit& split, const std::string& tokens_file) {
  if (tokens_file.empty()) return split.tokens;
  const std::string text = io::read_file(tokens_file);
  json listed;
  try {
    listed = json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(located(tokens_file, "malformed JSON near byte " + std::to_string(e.byte)));
  } catch (const json::out_of_range& e) {  // e.g. a number beyond a double's range (1e400)
    throw InputError(located(tokens_file, io::json_number_overflow_message(text, e)));
  }
  std::vector<std::string> out;
  if (listed.is_array()) {
    for (std::size_t i = 0; i < listed.size(); ++i) {
      if (!listed[i].is_string()) throw InputError(located(tokens_file, "entry " + std::to_string(i) + " is not a token"));
      out.push_back(listed[i].get<std::string>());
    }
  } else if (listed.is_object()) {  // e.g. a helper output or the devkit reference
    for (auto it = listed.begin(); it != listed.end(); ++it) out.push_back(it.key());
  } else {
    throw InputError(located(tokens_file, "expected a list of \"<instance>_<sample>\" tokens"));
  }
  const std::set<std::string> in_split(split.tokens.begin(), split.tokens.end());
  for (const std::string& t : out) {
    if (!in_split.count(t)) {
      throw InputError(located(tokens_file, "token " + t + " is not in split '" + split.name + "'"));
    }
  }
  return out;
}

struct HelperArgs : DatasetArgs {
  std::string split, tokens, out;
};

int run_helper(const HelperArgs& a) {
  check_output_path(a.out, "--out");
  const auto start = std::chrono::steady_clock::now();
  const ns::PredictionSplit split = ns::load_prediction_split(a.dataroot, a.split);
  const std::vector<std::string> tokens = selected_tokens(split, a.tokens);
  const ns::Tables t = load_tables(a);
  const ns::PredictHelper helper(t);
  json records = json::object();
  std::size_t null_velocity = 0, null_acceleration = 0, null_heading = 0;
  {
    Progress progress("helper", tokens.size(), !a.quiet);
    for (std::size_t i = 0; i < tokens.size(); ++i) {
      const data::AgentSample s = helper.agent_sample(tokens[i]);
      null_velocity += !s.speed_mps;
      null_acceleration += !s.acceleration_mps2;
      null_heading += !s.heading_change_rate_radps;
      records[tokens[i]] = ns::helper_record_json(s);
      progress.update(i + 1);
    }
  }
  io::write_text_atomic(a.out, records.dump() + "\n");
  print_summary({{"split", a.split},
                 {"split_source", split.source},
                 {"tokens", records.size()},
                 {"null_velocity", null_velocity},
                 {"null_acceleration", null_acceleration},
                 {"null_heading_change_rate", null_heading},
                 {"seconds", seconds_since(start)},
                 {"out", a.out}});
  return 0;
}

struct FuturesArgs : DatasetArgs {
  std::string split, out, states_out, tokens_out;
  std::vector<std::string> only_maps, except_maps;
};

int run_futures(const FuturesArgs& a) {
  check_output_path(a.out, "--out");
  if (!a.states_out.empty()) check_output_path(a.states_out, "--states-out");
  if (!a.tokens_out.empty()) check_output_path(a.tokens_out, "--tokens-out");
  const auto start = std::chrono::steady_clock::now();
  const ns::PredictionSplit split = ns::load_prediction_split(a.dataroot, a.split);
  const ns::Tables t = load_tables(a);
  const ns::PredictHelper helper(t);
  ns::FutureSetOptions options;
  options.show_progress = !a.quiet;
  options.only_maps = a.only_maps;
  options.except_maps = a.except_maps;
  const ns::SplitFutures f = ns::collect_futures(helper, split.tokens, options);
  if (f.tokens.empty()) {
    throw InputError("split '" + a.split + "' (" + split.source + ") has no agent with " +
                     std::to_string(options.horizon) + " future points" +
                     (f.skipped_map > 0 ? " on the maps asked for (--maps / --except-maps)" : "") +
                     ": nothing to write");
  }
  const std::size_t n = f.tokens.size();
  io::write_npy(a.out, {n, f.horizon, 2}, f.futures);
  if (!a.states_out.empty()) io::write_npy(a.states_out, {n, 3}, f.states);
  // Which agent each row is: a future's instance and scene (e.g. to hold out whole agents).
  if (!a.tokens_out.empty()) io::write_text_atomic(a.tokens_out, json(f.tokens).dump() + "\n");
  json summary = {{"split", a.split},
                  {"split_source", split.source},
                  {"n", n},
                  {"horizon", f.horizon},
                  {"skipped_short", f.skipped_short},
                  {"skipped_map", f.skipped_map},
                  {"seconds", seconds_since(start)},
                  {"out", a.out}};
  if (!a.states_out.empty()) {
    summary["states_out"] = a.states_out;
    summary["states_nan_to_zero"] = {{"speed", f.unknown_states[0]},
                                     {"acceleration", f.unknown_states[1]},
                                     {"yaw_rate", f.unknown_states[2]}};
  }
  if (!a.tokens_out.empty()) summary["tokens_out"] = a.tokens_out;
  print_summary(summary);
  return 0;
}

void add_dataset_flags(CLI::App* c, DatasetArgs& a) {
  c->add_option("--dataroot", a.dataroot, "nuScenes dataroot (holds VERSION/ and maps/)")->required();
  c->add_option("--version", a.version, "Table version folder, e.g. v1.0-mini, v1.0-trainval")
      ->capture_default_str();
  c->add_flag("--quiet", a.quiet, "No progress on stderr");
}

}  // namespace

void add_nuscenes_commands(CLI::App& app, Action& action) {
  CLI::App* nuscenes = app.add_subcommand("nuscenes", "Read nuScenes: tables, splits, agent samples");
  nuscenes->require_subcommand(1);
  {
    auto args = std::make_shared<DatasetArgs>();
    CLI::App* c = nuscenes->add_subcommand("info", "Table sizes, maps and split sizes of a dataroot");
    add_dataset_flags(c, *args);
    c->callback([&action, args] { action = [args] { return run_info(*args); }; });
  }
  {
    auto args = std::make_shared<HelperArgs>();
    CLI::App* c = nuscenes->add_subcommand(
        "helper", "The devkit PredictHelper's quantities per token, as JSON");
    add_dataset_flags(c, *args);
    c->add_option("--split", args->split, "mini_train | mini_val | train | train_val | val | a splits.json name")
        ->required();
    c->add_option("--tokens", args->tokens, "JSON list of tokens (or object keyed by token) within the split");
    c->add_option("--out", args->out, "Output JSON {token: record}")->required();
    c->callback([&action, args] { action = [args] { return run_helper(*args); }; });
  }
  {
    auto args = std::make_shared<FuturesArgs>();
    CLI::App* c = nuscenes->add_subcommand(
        "futures", "Agent-frame 6 s futures of a split [N, 12, 2] (.npy), for set building");
    add_dataset_flags(c, *args);
    c->add_option("--split", args->split, "Split name")->required();
    c->add_option("--out", args->out, "Futures [N, 12, 2] float32 .npy")->required();
    c->add_option("--states-out", args->states_out,
                  "Present states [N, 3] (speed m/s, accel m/s^2, yaw rate rad/s; NaN -> 0) float32 .npy");
    c->add_option("--tokens-out", args->tokens_out,
                  "The instance_sample token of each future, in row order (JSON list)");
    c->add_option("--maps", args->only_maps, "Only agents on these maps, comma separated (held-out places)")
        ->delimiter(',');
    c->add_option("--except-maps", args->except_maps, "No agents on these maps, comma separated")->delimiter(',');
    c->callback([&action, args] { action = [args] { return run_futures(*args); }; });
  }
}

}  // namespace covernet::cli
