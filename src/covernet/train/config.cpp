// The training config file: one JSON object (see docs/training.md for every field).

#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <type_traits>

#include "covernet/core/error.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/train/train.hpp"
#include "covernet/train/trainer.hpp"

namespace covernet::train {

namespace {

using nlohmann::json;

// Reads the fields of one JSON object, each at most once, and refuses keys it was not
// asked about (a misspelt field is an error, not a silent default).
class Fields {
 public:
  // `section`: the field that holds this object ("" for the top level), for the message.
  Fields(const json& j, std::string where, const std::string& section = "") : j_(j), where_(std::move(where)) {
    if (!j_.is_object()) {
      throw InputError(located(where_, (section.empty() ? std::string("the top level") : "field '" + section + "'") +
                                           " must be a JSON object, got " + io::json_excerpt(j_)));
    }
  }
  const std::string& where() const { return where_; }
  std::string field(const std::string& key) const { return where_ + ": field '" + key + "'"; }

  const json* get(const std::string& key) {
    seen_.insert(key);
    const auto it = j_.find(key);
    return it == j_.end() ? nullptr : &*it;
  }
  void number(const std::string& key, double& out) {
    if (const json* v = get(key)) {
      if (!v->is_number()) throw InputError(field(key) + ": expected a number, got " + io::json_excerpt(*v));
      out = v->get<double>();
      if (!std::isfinite(out)) throw InputError(field(key) + ": not finite");
    }
  }
  template <typename Int>
  void integer(const std::string& key, Int& out) {
    if (const json* v = get(key)) {
      if (!v->is_number_integer()) throw InputError(field(key) + ": expected an integer, got " + io::json_excerpt(*v));
      if (std::is_unsigned_v<Int> && v->is_number_integer() && !v->is_number_unsigned() && v->get<std::int64_t>() < 0) {
        throw InputError(field(key) + ": must be >= 0, got " + io::json_excerpt(*v));
      }
      // nlohmann's get<int> would wrap 4294967297 to 1: refuse what Int cannot hold.
      using Limits = std::numeric_limits<Int>;
      bool fits = false;
      if (v->is_number_unsigned()) {
        fits = v->get<std::uint64_t>() <= static_cast<std::uint64_t>(Limits::max());
      } else {
        const std::int64_t x = v->get<std::int64_t>();
        fits = x >= static_cast<std::int64_t>(Limits::min()) &&
               (std::is_unsigned_v<Int> || x <= static_cast<std::int64_t>(Limits::max()));
      }
      if (!fits) {
        throw InputError(field(key) + ": " + io::json_excerpt(*v) + " is out of range (at most " +
                         std::to_string(std::numeric_limits<Int>::max()) + ")");
      }
      out = v->get<Int>();
    }
  }
  void string(const std::string& key, std::string& out) {
    if (const json* v = get(key)) {
      if (!v->is_string()) throw InputError(field(key) + ": expected a string, got " + io::json_excerpt(*v));
      out = v->get<std::string>();
    }
  }
  void path(const std::string& key, std::filesystem::path& out) {
    std::string s = out.string();
    string(key, s);
    out = s;
  }
  void boolean(const std::string& key, bool& out) {
    if (const json* v = get(key)) {
      if (!v->is_boolean()) throw InputError(field(key) + ": expected true or false, got " + io::json_excerpt(*v));
      out = v->get<bool>();
    }
  }
  void finish() const {
    for (const auto& [key, value] : j_.items()) {
      if (!seen_.count(key)) throw InputError(located(where_, "unknown field '" + io::cut_for_message(key) + "'"));
    }
  }

 private:
  const json& j_;
  std::string where_;
  std::set<std::string> seen_;
};

void parse_raster(const json& j, const std::string& where, raster::RasterParams& r) {
  Fields f(j, where, "raster");
  f.number("resolution_m", r.resolution_m);
  f.number("meters_ahead", r.meters_ahead);
  f.number("meters_behind", r.meters_behind);
  f.number("meters_left", r.meters_left);
  f.number("meters_right", r.meters_right);
  f.number("history_s", r.history_s);
  std::string fade(raster::fade_mode_name(r.fade));
  f.string("fade", fade);
  const auto mode = raster::parse_fade_mode(fade);
  if (!mode) throw InputError(f.field("fade") + ": \"" + fade + "\" is not \"value\" or \"saturation\"");
  r.fade = *mode;
  f.boolean("devkit_parity", r.devkit_parity);
  f.finish();
}

}  // namespace

std::string validate_train_config(const TrainConfig& c) {
  auto bad = [](const std::string& field, const std::string& value, const std::string& rule) {
    return "field '" + field + "' = " + value + ": " + rule;
  };
  if (c.optimizer != "sgd" && c.optimizer != "adam") {
    return bad("optimizer.name", "\"" + c.optimizer + "\"", "must be \"sgd\" or \"adam\"");
  }
  if (!(c.lr > 0.0) || !std::isfinite(c.lr)) return bad("optimizer.lr", std::to_string(c.lr), "must be > 0");
  if (!(c.momentum >= 0.0 && c.momentum < 1.0)) {
    return bad("optimizer.momentum", std::to_string(c.momentum), "must be in [0, 1)");
  }
  if (!(c.weight_decay >= 0.0) || !std::isfinite(c.weight_decay)) {
    return bad("optimizer.weight_decay", std::to_string(c.weight_decay), "must be >= 0");
  }
  if (!(c.lr_drop_factor > 0.0 && c.lr_drop_factor <= 1.0)) {
    return bad("schedule.lr_drop_factor", std::to_string(c.lr_drop_factor), "must be in (0, 1]");
  }
  for (std::size_t i = 0; i < c.lr_drop_epochs.size(); ++i) {
    const int e = c.lr_drop_epochs[i];
    if (e < 1 || e >= c.epochs) {
      return bad("schedule.lr_drop_epochs[" + std::to_string(i) + "]", std::to_string(e),
                 "must be in [1, epochs - 1] (the lr drops after that many epochs)");
    }
    if (i > 0 && e <= c.lr_drop_epochs[i - 1]) {
      return bad("schedule.lr_drop_epochs[" + std::to_string(i) + "]", std::to_string(e), "must be increasing");
    }
  }
  if (c.batch_size < 1) return bad("batch_size", std::to_string(c.batch_size), "must be >= 1");
  if (c.epochs < 1) return bad("epochs", std::to_string(c.epochs), "must be >= 1");
  if (c.threads < 0) return bad("threads", std::to_string(c.threads), "must be >= 0 (0: all cores)");
  if (c.loader_threads < 0) return bad("loader_threads", std::to_string(c.loader_threads), "must be >= 0 (0: all cores)");
  if (c.checkpoint_every_steps < 0) {
    return bad("checkpoint_every_steps", std::to_string(c.checkpoint_every_steps), "must be >= 0 (0: epoch end only)");
  }
  if (c.model.horizon_points < 1) {
    return bad("model.horizon_points", std::to_string(c.model.horizon_points), "must be >= 1");
  }
  return "";
}

std::string validate_train_config_with_raster(const TrainConfig& c) {
  if (std::string problem = validate_train_config(c); !problem.empty()) return problem;
  if (std::string problem = c.raster.validate(); !problem.empty()) return "raster: " + problem;
  if (c.raster.rows() != c.model.input_rows || c.raster.cols() != c.model.input_cols) {
    return "field 'model.input_rows'/'input_cols' = " + std::to_string(c.model.input_rows) + "x" +
           std::to_string(c.model.input_cols) + ": must equal the raster's size " + std::to_string(c.raster.rows()) +
           "x" + std::to_string(c.raster.cols()) + " ((ahead + behind) / resolution x (left + right) / resolution)";
  }
  return "";
}

TrainConfig parse_train_config(const json& j, const std::string& where) {
  TrainConfig c;
  Fields top(j, where);
  const json* model = top.get("model");
  if (model == nullptr) throw InputError(located(where, "missing field 'model'"));
  c.model = model::parse_model_config(*model, where + ": model");
  if (const json* data = top.get("data")) {
    Fields f(*data, where + ": data", "data");
    f.path("dataroot", c.dataroot);
    f.string("version", c.version);
    f.string("train_split", c.train_split);
    f.string("val_split", c.val_split);
    f.integer("max_train_samples", c.max_train_samples);
    f.integer("max_val_samples", c.max_val_samples);
    f.finish();
  }
  if (const json* r = top.get("raster")) parse_raster(*r, where + ": raster", c.raster);
  const json* opt = top.get("optimizer");
  std::string opt_key = "optimizer";
  if (const json* alt = top.get("optimiser")) {
    if (opt != nullptr) throw InputError(located(where, "both 'optimizer' and 'optimiser' given; keep one"));
    opt = alt;
    opt_key = "optimiser";
  }
  if (opt != nullptr) {
    Fields f(*opt, where + ": optimizer", opt_key);
    f.string("name", c.optimizer);
    f.number("lr", c.lr);
    f.number("momentum", c.momentum);
    f.number("weight_decay", c.weight_decay);
    f.finish();
  }
  if (const json* s = top.get("schedule")) {
    Fields f(*s, where + ": schedule", "schedule");
    if (const json* drops = f.get("lr_drop_epochs")) {
      if (!drops->is_array()) throw InputError(f.field("lr_drop_epochs") + ": expected an array of epochs");
      c.lr_drop_epochs.clear();
      for (std::size_t i = 0; i < drops->size(); ++i) {
        const json& e = (*drops)[i];
        // Epochs are ints: anything beyond one (which get<int> would wrap) is refused here.
        const bool in_range = e.is_number_unsigned() ? e.get<std::uint64_t>() <= 1000000
                                                     : e.is_number_integer() && e.get<std::int64_t>() >= -1000000 &&
                                                           e.get<std::int64_t>() <= 1000000;
        if (!in_range) {
          throw InputError(f.field("lr_drop_epochs") + ": element " + std::to_string(i) + " (" + io::json_excerpt(e) +
                           ") is not an integer in -1e6 .. 1e6");
        }
        c.lr_drop_epochs.push_back(e.get<int>());
      }
    }
    f.number("lr_drop_factor", c.lr_drop_factor);
    f.finish();
  }
  top.integer("batch_size", c.batch_size);
  top.integer("epochs", c.epochs);
  top.integer("seed", c.seed);
  top.integer("threads", c.threads);
  top.integer("loader_threads", c.loader_threads);
  top.integer("checkpoint_every_steps", c.checkpoint_every_steps);
  top.finish();
  if (std::string problem = validate_train_config_with_raster(c); !problem.empty()) {
    throw InputError(located(where, problem));
  }
  return c;
}

TrainConfig load_train_config(const std::filesystem::path& path) {
  return parse_train_config(io::read_json_file(path), path.string());
}

json to_json(const TrainConfig& c) {
  const raster::RasterParams& r = c.raster;
  return {{"model", model::to_json(c.model)},
          {"data",
           {{"dataroot", c.dataroot.string()},
            {"version", c.version},
            {"train_split", c.train_split},
            {"val_split", c.val_split},
            {"max_train_samples", c.max_train_samples},
            {"max_val_samples", c.max_val_samples}}},
          {"raster",
           {{"resolution_m", r.resolution_m},
            {"meters_ahead", r.meters_ahead},
            {"meters_behind", r.meters_behind},
            {"meters_left", r.meters_left},
            {"meters_right", r.meters_right},
            {"history_s", r.history_s},
            {"fade", std::string(raster::fade_mode_name(r.fade))},
            {"devkit_parity", r.devkit_parity}}},
          {"optimizer", {{"name", c.optimizer}, {"lr", c.lr}, {"momentum", c.momentum}, {"weight_decay", c.weight_decay}}},
          {"schedule", {{"lr_drop_epochs", c.lr_drop_epochs}, {"lr_drop_factor", c.lr_drop_factor}}},
          {"batch_size", c.batch_size},
          {"epochs", c.epochs},
          {"seed", c.seed},
          {"threads", c.threads},
          {"loader_threads", c.loader_threads},
          {"checkpoint_every_steps", c.checkpoint_every_steps}};
}

}  // namespace covernet::train
