#include "covernet/config/train_config.hpp"

#include <cmath>

#include "covernet/core/error.hpp"
#include "covernet/io/json_file.hpp"

namespace covernet::config {

using nlohmann::json;

namespace {

std::string bad(const std::string& field, const std::string& value, const std::string& rule) {
  return field + " = " + value + ": " + rule;
}

void read_raster_fields(ObjectReader& r, raster::RasterOptions& o) {
  // The file's spellings predate the unit-suffixed names of RasterOptions; kept so that
  // users' configs keep working.
  r.number("resolution_m", o.resolution_m_per_px);
  r.number("meters_ahead", o.ahead_m);
  r.number("meters_behind", o.behind_m);
  r.number("meters_left", o.left_m);
  r.number("meters_right", o.right_m);
  r.number("history_s", o.history_s);
  std::string fade(raster::fade_mode_name(o.fade));
  r.string("fade", fade);
  const auto mode = raster::parse_fade_mode(fade);
  if (!mode) r.fail("fade", "'" + io::cut_for_message(fade) + "' is not one of value, saturation");
  o.fade = *mode;
  r.boolean("devkit_parity", o.devkit_parity);
}

void read_lr_drop_epochs(ObjectReader& r, std::vector<int>& out) {
  // Epochs are ints: anything beyond one (which get<int> would wrap) is refused.
  r.integers("lr_drop_epochs", out, -1000000, 1000000, /*distinct=*/false);
}

}  // namespace

std::string TrainConfig::validate_optimisation() const {
  if (!(lr > 0.0) || !std::isfinite(lr)) return bad("optimizer.lr", std::to_string(lr), "must be > 0");
  if (!(momentum >= 0.0 && momentum < 1.0)) {
    return bad("optimizer.momentum", std::to_string(momentum), "must be in [0, 1)");
  }
  if (!(weight_decay >= 0.0) || !std::isfinite(weight_decay)) {
    return bad("optimizer.weight_decay", std::to_string(weight_decay), "must be >= 0");
  }
  if (!(lr_drop_factor > 0.0 && lr_drop_factor <= 1.0)) {
    return bad("schedule.lr_drop_factor", std::to_string(lr_drop_factor), "must be in (0, 1]");
  }
  for (std::size_t i = 0; i < lr_drop_epochs.size(); ++i) {
    const int e = lr_drop_epochs[i];
    const std::string field = "schedule.lr_drop_epochs[" + std::to_string(i) + "]";
    if (e < 1 || e >= epochs) {
      return bad(field, std::to_string(e), "must be in [1, epochs - 1] (the lr drops after that many epochs)");
    }
    if (i > 0 && e <= lr_drop_epochs[i - 1]) return bad(field, std::to_string(e), "must be increasing");
  }
  if (batch_size < 1) return bad("batch_size", std::to_string(batch_size), "must be >= 1");
  if (epochs < 1) return bad("epochs", std::to_string(epochs), "must be >= 1");
  if (threads < 0) return bad("threads", std::to_string(threads), "must be >= 0 (0: all cores)");
  if (loader_threads < 0) return bad("loader_threads", std::to_string(loader_threads), "must be >= 0 (0: all cores)");
  if (checkpoint_every_steps < 0) {
    return bad("checkpoint_every_steps", std::to_string(checkpoint_every_steps), "must be >= 0 (0: epoch end only)");
  }
  if (!valid_device_name(device)) {
    return bad("device", "'" + io::cut_for_message(device) + "'", "must be auto, cpu, cuda or cuda:N");
  }
  if (accumulation_steps < 1) return bad("accumulation_steps", std::to_string(accumulation_steps), "must be >= 1");
  if (batch_size % accumulation_steps != 0) {
    return bad("accumulation_steps", std::to_string(accumulation_steps),
               "must divide batch_size = " + std::to_string(batch_size) + " (equal micro-batches)");
  }
  if (std::string problem = init.validate(); !problem.empty()) return problem;
  if (std::string problem = augmentation.validate(); !problem.empty()) return problem;
  if (!(memory_limit_gb >= 0.0)) {
    return bad("memory_limit_gb", std::to_string(memory_limit_gb), "must be >= 0 (0: what the device has available)");
  }
  return "";
}

bool valid_device_name(std::string_view device) {
  if (device == "auto" || device == "cpu" || device == "cuda") return true;
  if (!device.starts_with("cuda:") || device.size() == 5 || device.size() > 8) return false;
  for (char ch : device.substr(5)) {
    if (ch < '0' || ch > '9') return false;
  }
  return true;
}

std::string TrainConfig::validate() const {
  if (std::string problem = validate_optimisation(); !problem.empty()) return problem;
  if (std::string problem = model.validate(); !problem.empty()) return "model." + problem;
  if (std::string problem = raster.validate(); !problem.empty()) return "raster." + problem;
  if (!selection_split().empty()) {
    // By name only: a dataroot's splits.json may define any split name (the challenge's
    // too), so scenes are compared by train() once it has the dataroot.
    if (const SplitProblem problem = split_roles_problem(split_roles(), names_only_resolver()); !problem.empty()) {
      return "data." + problem.field + ": " + problem.what;
    }
  }
  if (raster.rows() != model.input_rows || raster.cols() != model.input_cols) {
    return "model.input_rows/input_cols = " + std::to_string(model.input_rows) + " x " +
           std::to_string(model.input_cols) + ": must equal the raster's size " + std::to_string(raster.rows()) +
           " x " + std::to_string(raster.cols()) + " ((ahead + behind) / resolution x (left + right) / resolution)";
  }
  return "";
}

SplitRoles TrainConfig::split_roles() const {
  SplitRoles roles;
  roles.train = train_split;
  roles.select = selection_split();
  roles.eval = select_split.empty() ? std::string() : val_split;  // without select_split, val_split selects
  roles.allow_selection_on_eval = allow_selection_on_eval_split;
  roles.select_field = select_split.empty() ? "val_split" : "select_split";
  return roles;
}

void read_train_fields(ObjectReader& top, TrainConfig& c) {
  if (auto model = top.object("model")) {
    read_model_fields(*model, c.model);
    model->finish();
  }
  if (auto data = top.object("data")) {
    data->path("dataroot", c.dataroot);
    data->string("version", c.version);
    data->string("train_split", c.train_split);
    data->string("val_split", c.val_split);
    data->string("select_split", c.select_split);
    data->boolean("allow_selection_on_eval_split", c.allow_selection_on_eval_split);
    read_derived_splits(*data, c.splits);
    data->integer("max_train_samples", c.max_train_samples);
    data->integer("max_val_samples", c.max_val_samples);
    data->finish();
  }
  if (auto raster = top.object("raster")) {
    read_raster_fields(*raster, c.raster);
    raster->finish();
  }
  if (top.has("optimizer") && top.has("optimiser")) top.fail("optimiser", "both 'optimizer' and 'optimiser' given; keep one");
  auto optimizer = top.has("optimiser") ? top.object("optimiser") : top.object("optimizer");
  if (optimizer) {
    optimizer->enumeration("name", c.optimizer);
    optimizer->number("lr", c.lr);
    optimizer->number("momentum", c.momentum);
    optimizer->number("weight_decay", c.weight_decay);
    optimizer->finish();
  }
  if (auto schedule = top.object("schedule")) {
    read_lr_drop_epochs(*schedule, c.lr_drop_epochs);
    schedule->number("lr_drop_factor", c.lr_drop_factor);
    schedule->finish();
  }
  top.integer("batch_size", c.batch_size);
  top.integer("epochs", c.epochs);
  top.integer("seed", c.seed);
  top.integer("threads", c.threads);
  top.integer("loader_threads", c.loader_threads);
  top.integer("checkpoint_every_steps", c.checkpoint_every_steps);
  top.string("device", c.device);
  top.enumeration("mixed_precision", c.mixed_precision);
  top.integer("accumulation_steps", c.accumulation_steps);
  top.boolean("channels_last", c.channels_last);
  top.boolean("cudnn_benchmark", c.cudnn_benchmark);
  top.number("memory_limit_gb", c.memory_limit_gb, 0.0);
  top.enumeration("fit_memory", c.fit_memory);
  if (auto init = top.object("init")) {
    read_init_fields(*init, c.init);
    init->finish();
  }
  if (auto augmentation = top.object("augmentation")) {
    read_augmentation_fields(*augmentation, c.augmentation);
    augmentation->finish();
  }
}

TrainConfig parse_train_config(const json& j, const std::string& where) {
  ObjectReader top(j, where);
  top.require("model", "the model's object, docs/training.md");
  TrainConfig c;
  read_train_fields(top, c);
  top.finish();
  if (std::string problem = c.validate(); !problem.empty()) top.fail("", problem);
  return c;
}

TrainConfig load_train_config(const std::filesystem::path& path) {
  return parse_train_config(io::read_json_file(path), path.string());
}

json to_json(const TrainConfig& c) {
  const raster::RasterOptions& r = c.raster;
  json j = {{"model", to_json(c.model)},
            {"data",
             {{"dataroot", c.dataroot.string()},
              {"version", c.version},
              {"train_split", c.train_split},
              {"val_split", c.val_split},
              {"select_split", c.select_split},
              {"allow_selection_on_eval_split", c.allow_selection_on_eval_split},
              {"splits", to_json(c.splits)},
              {"max_train_samples", c.max_train_samples},
              {"max_val_samples", c.max_val_samples}}},
            {"raster",
             {{"resolution_m", r.resolution_m_per_px},
              {"meters_ahead", r.ahead_m},
              {"meters_behind", r.behind_m},
              {"meters_left", r.left_m},
              {"meters_right", r.right_m},
              {"history_s", r.history_s},
              {"fade", std::string(raster::fade_mode_name(r.fade))},
              {"devkit_parity", r.devkit_parity}}},
            {"optimizer",
             {{"name", name(c.optimizer)}, {"lr", c.lr}, {"momentum", c.momentum}, {"weight_decay", c.weight_decay}}},
            {"schedule", {{"lr_drop_epochs", c.lr_drop_epochs}, {"lr_drop_factor", c.lr_drop_factor}}},
            {"batch_size", c.batch_size},
            {"epochs", c.epochs},
            {"seed", c.seed},
            {"threads", c.threads},
            {"loader_threads", c.loader_threads},
            {"checkpoint_every_steps", c.checkpoint_every_steps},
            {"device", c.device},
            {"mixed_precision", name(c.mixed_precision)},
            {"accumulation_steps", c.accumulation_steps},
            {"channels_last", c.channels_last},
            {"cudnn_benchmark", c.cudnn_benchmark},
            {"memory_limit_gb", c.memory_limit_gb},
            {"fit_memory", name(c.fit_memory)}};
  // Only when given: "init" always names a checkpoint, and configs (checkpoints' too,
  // and the experiment's stage hashes) without one stay as they were.
  if (c.init.enabled()) j["init"] = to_json(c.init);
  // Likewise only when any option differs from its default (off).
  if (c.augmentation != config::AugmentationConfig{}) j["augmentation"] = to_json(c.augmentation);
  return j;
}

double learning_rate(const TrainConfig& config, int epoch) {
  double lr = config.lr;
  for (int drop : config.lr_drop_epochs) {
    if (drop <= epoch) lr *= config.lr_drop_factor;
  }
  return lr;
}

}  // namespace covernet::config
