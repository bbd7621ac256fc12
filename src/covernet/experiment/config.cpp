#include "covernet/experiment/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/io/json_file.hpp"

namespace covernet::experiment {

using nlohmann::json;

namespace {

// A JSON object read field by field: every read names "<where>: <path>.<key>", and
// finish() rejects keys nobody read (typos must not be silently ignored).
class Reader {
 public:
  Reader(const json& j, std::string where, std::string path) : j_(j), where_(std::move(where)), path_(std::move(path)) {
    if (!j_.is_object()) fail("", "must be a JSON object");
  }

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw InputError(located(where_, field(key) + ": " + what));
  }
  std::string field(const std::string& key) const {
    if (key.empty()) return path_.empty() ? std::string("top level") : path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  bool has(const std::string& key) const { return j_.contains(key); }
  const json* get(const std::string& key) {
    seen_.insert(key);
    auto it = j_.find(key);
    return it == j_.end() || it->is_null() ? nullptr : &*it;
  }

  void string(const std::string& key, std::string& out, bool required = false) {
    const json* v = get(key);
    if (!v) {
      if (required) fail(key, "is required (a string)");
      return;
    }
    if (!v->is_string()) fail(key, "must be a string, got " + io::json_excerpt(*v));
    out = v->get<std::string>();
  }
  void number(const std::string& key, double& out, double min, bool min_exclusive = false) {
    const json* v = get(key);
    if (!v) return;
    if (!v->is_number()) fail(key, "must be a number, got " + io::json_excerpt(*v));
    const double x = v->get<double>();
    if (!std::isfinite(x) || (min_exclusive ? !(x > min) : !(x >= min))) {
      fail(key, io::json_excerpt(*v) + " must be " + (min_exclusive ? "> " : ">= ") + format_number(min));
    }
    out = x;
  }
  template <typename Int>
  void integer(const std::string& key, Int& out, long long min) {
    const json* v = get(key);
    if (!v) return;
    if (!v->is_number_integer()) fail(key, "must be an integer, got " + io::json_excerpt(*v));
    // get<long long> would wrap 2^64 - 1 to -1 and static_cast<int> 2^32 + 1 to 1.
    const long long max = static_cast<long long>(std::min<unsigned long long>(
        std::numeric_limits<Int>::max(), std::numeric_limits<long long>::max()));
    if (v->is_number_unsigned() ? v->get<unsigned long long>() > static_cast<unsigned long long>(max)
                                : v->get<long long>() > max) {
      fail(key, io::json_excerpt(*v) + " is out of range (at most " + std::to_string(max) + ")");
    }
    const long long x = v->get<long long>();
    if (x < min) fail(key, std::to_string(x) + " must be >= " + std::to_string(min));
    out = static_cast<Int>(x);
  }
  void boolean(const std::string& key, bool& out) {
    const json* v = get(key);
    if (!v) return;
    if (!v->is_boolean()) fail(key, "must be true or false, got " + io::json_excerpt(*v));
    out = v->get<bool>();
  }
  // Positive finite distances (or speeds >= 0 with allow_zero).
  void numbers(const std::string& key, std::vector<double>& out, bool allow_zero = false) {
    const json* v = get(key);
    if (!v) return;
    if (!v->is_array()) fail(key, "must be an array of numbers, got " + io::json_excerpt(*v));
    out.clear();
    for (std::size_t i = 0; i < v->size(); ++i) {
      const json& e = (*v)[i];
      const std::string at = key + "[" + std::to_string(i) + "]";
      if (!e.is_number()) fail(at, "must be a number, got " + io::json_excerpt(e));
      const double x = e.get<double>();
      if (!std::isfinite(x) || (allow_zero ? x < 0.0 : !(x > 0.0))) {
        fail(at, io::json_excerpt(e) + (allow_zero ? " must be >= 0" : " must be > 0"));
      }
      if (std::find(out.begin(), out.end(), x) != out.end()) fail(at, io::json_excerpt(e) + " is listed twice");
      out.push_back(x);
    }
  }
  void integers(const std::string& key, std::vector<int>& out, int min) {
    const json* v = get(key);
    if (!v) return;
    if (!v->is_array()) fail(key, "must be an array of integers, got " + io::json_excerpt(*v));
    out.clear();
    for (std::size_t i = 0; i < v->size(); ++i) {
      const json& e = (*v)[i];
      const std::string at = key + "[" + std::to_string(i) + "]";
      if (!e.is_number_integer() || e.get<long long>() < min || e.get<long long>() > 100000) {
        fail(at, io::json_excerpt(e) + " must be an integer in [" + std::to_string(min) + ", 100000]");
      }
      const int x = e.get<int>();
      if (std::find(out.begin(), out.end(), x) != out.end()) fail(at, io::json_excerpt(e) + " is listed twice");
      out.push_back(x);
    }
  }
  void object(const std::string& key, json& out) {
    const json* v = get(key);
    if (!v) return;
    if (!v->is_object()) fail(key, "must be a JSON object, got " + io::json_excerpt(*v));
    out = *v;
  }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      if (!seen_.count(it.key())) fail(io::cut_for_message(it.key()), "unknown field (see docs/experiment.md)");
    }
  }
  const std::string& where() const { return where_; }

 private:
  const json& j_;
  std::string where_, path_;
  std::set<std::string> seen_;
};

DataConfig parse_data(const json& j, const std::string& where) {
  Reader r(j, where, "data");
  DataConfig d;
  r.string("source", d.source, true);
  if (d.source != "synth" && d.source != "nuscenes") {
    r.fail("source", "'" + d.source + "' is not one of synth, nuscenes");
  }
  if (d.source == "synth") {
    r.integer("scenes", d.scenes, 1);
    long long seed = 0;
    r.integer("seed", seed, 0);
    d.seed = static_cast<std::uint64_t>(seed);
    r.number("val_fraction", d.val_fraction, 0.0, true);
    if (d.val_fraction >= 1.0) r.fail("val_fraction", format_number(d.val_fraction) + " must be < 1");
    if (d.scenes < 2) r.fail("scenes", std::to_string(d.scenes) + ": a train and a val scene need >= 2");
    d.version = "v1.0-synth";
    r.string("version", d.version);
  } else {
    std::string root;
    r.string("dataroot", root);
    d.dataroot = root;
    r.string("version", d.version, true);
  }
  r.string("train_split", d.train_split);
  r.string("val_split", d.val_split);
  if (d.train_split.empty()) r.fail("train_split", "must not be empty");
  if (d.val_split.empty()) r.fail("val_split", "must not be empty");
  safe_file_stem(d.version, "data.version", where);
  r.finish();
  return d;
}

SetsConfig parse_sets(const json& j, const std::string& where) {
  Reader r(j, where, "sets");
  SetsConfig s;
  r.numbers("fixed_epsilons_m", s.fixed_epsilons_m);
  r.integers("fixed_sizes", s.fixed_sizes, 1);
  r.numbers("dynamic_epsilons_m", s.dynamic_epsilons_m);
  r.integers("dynamic_sizes", s.dynamic_sizes, 1);
  r.number("dynamic_sizes_epsilon_m", s.dynamic_sizes_epsilon_m, 0.0, true);
  r.numbers("hybrid_epsilons_m", s.hybrid_epsilons_m);
  r.numbers("curve_epsilons_m", s.curve_epsilons_m);
  r.numbers("coverage_epsilons_m", s.coverage_epsilons_m);
  r.numbers("picture_speeds_mps", s.picture_speeds_mps, /*allow_zero=*/true);
  r.string("control_grid", s.control_grid);
  if (s.coverage_epsilons_m.empty()) r.fail("coverage_epsilons_m", "needs at least one epsilon");
  r.finish();
  return s;
}

ModelEntry parse_model(const json& j, const std::string& where, const std::string& path) {
  Reader r(j, where, path);
  ModelEntry m;
  r.string("name", m.name, true);
  if (const std::string why = unsafe_file_stem_reason(m.name); !why.empty()) {
    r.fail("name", "'" + m.name + "' cannot be a file name: " + why);
  }
  r.string("kind", m.kind, true);
  const auto& kinds = model_kinds();
  if (std::find(kinds.begin(), kinds.end(), m.kind) == kinds.end()) {
    std::string list;
    for (const auto& k : kinds) list += (list.empty() ? "" : ", ") + k;
    r.fail("kind", "'" + m.kind + "' is not one of " + list);
  }
  r.string("set", m.set);
  r.integer("num_modes", m.num_modes, 1);
  r.string("label", m.label);
  r.object("model", m.model);
  r.object("training", m.training);
  if (m.kind == "covernet" || m.kind == "multipath") {
    if (m.set.empty()) r.fail("set", "is required for kind " + m.kind + " (a set of the sets section, e.g. fixed_eps4)");
    if (r.has("num_modes")) r.fail("num_modes", "is given by the set for kind " + m.kind);
  } else if (m.kind == "mtp") {
    if (m.num_modes < 1) r.fail("num_modes", "is required for kind mtp (1, 3, 16, 64 in the paper)");
    if (!m.set.empty()) r.fail("set", "is not used by kind mtp");
  } else {
    if (!m.set.empty()) r.fail("set", "is not used by the physics baseline " + m.kind);
    if (r.has("num_modes")) r.fail("num_modes", "is not used by the physics baseline " + m.kind);
    if (!m.model.empty() || !m.training.empty()) {
      r.fail(m.model.empty() ? "training" : "model", "is not used by the physics baseline " + m.kind);
    }
  }
  for (const char* owned : {"kind", "trajectory_set", "num_modes", "dynamic_anchors"}) {
    if (m.model.contains(owned)) {
      r.fail(std::string("model.") + owned, "is set by the experiment from the entry's kind/set/num_modes");
    }
  }
  if (m.training.contains("data")) {
    for (const char* owned : {"dataroot", "version", "train_split", "val_split"}) {
      if (m.training["data"].contains(owned)) {
        r.fail(std::string("training.data.") + owned, "is set by the experiment from its data section");
      }
    }
  }
  r.finish();
  return m;
}

EvaluationConfig parse_evaluation(const json& j, const std::string& where) {
  Reader r(j, where, "evaluation");
  EvaluationConfig e;
  r.integer("max_samples", e.max_samples, 0);
  r.integer("hit_k_max", e.hit_k_max, 1);
  r.number("hit_distance_m", e.hit_distance_m, 0.0, true);
  r.integer("top_modes", e.top_modes, 1);
  if (e.top_modes > 25) r.fail("top_modes", std::to_string(e.top_modes) + " must be <= 25 (the challenge's limit)");
  if (e.hit_k_max > e.top_modes) {
    r.fail("hit_k_max", std::to_string(e.hit_k_max) + " must be <= top_modes (" + std::to_string(e.top_modes) + ")");
  }
  r.boolean("off_road", e.off_road);
  r.integer("examples", e.examples, 0);
  if (e.examples > 8) r.fail("examples", std::to_string(e.examples) + " must be <= 8");
  if (const json* v = r.get("example_models")) {
    if (!v->is_array()) r.fail("example_models", "must be an array of model names");
    for (const json& n : *v) {
      if (!n.is_string()) r.fail("example_models", "must be an array of model names, got " + io::json_excerpt(n));
      e.example_models.push_back(n.get<std::string>());
    }
  }
  r.finish();
  return e;
}

}  // namespace

bool ModelEntry::learned() const { return kind == "covernet" || kind == "mtp" || kind == "multipath"; }

const ModelEntry* ExperimentConfig::find_model(const std::string& model_name) const {
  for (const ModelEntry& m : models) {
    if (m.name == model_name) return &m;
  }
  return nullptr;
}

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string SetSpec::file() const { return "sets/" + name + (kind == "fixed" ? ".npy" : ".json"); }

std::vector<SetSpec> set_specs(const SetsConfig& sets) {
  std::vector<SetSpec> out;
  for (double e : sets.fixed_epsilons_m) out.push_back({"fixed_eps" + format_number(e), "fixed", e, 0});
  for (int k : sets.fixed_sizes) out.push_back({"fixed_k" + std::to_string(k), "fixed", 0.0, k});
  for (double e : sets.dynamic_epsilons_m) out.push_back({"dynamic_eps" + format_number(e), "dynamic", e, 0});
  for (int k : sets.dynamic_sizes) {
    out.push_back({"dynamic_k" + std::to_string(k), "dynamic", sets.dynamic_sizes_epsilon_m, k});
  }
  for (double e : sets.hybrid_epsilons_m) out.push_back({"hybrid_eps" + format_number(e), "hybrid", e, 0});
  return out;
}

const std::vector<std::string>& model_kinds() {
  static const std::vector<std::string> kinds = {"constant_velocity_heading", "physics_oracle", "mtp",
                                                 "multipath", "covernet"};
  return kinds;
}

ExperimentConfig parse_experiment_config(const json& j, const std::string& where) {
  Reader r(j, where, "");
  ExperimentConfig c;
  c.source = where;
  r.string("name", c.name);
  if (const std::string why = unsafe_file_stem_reason(c.name); !why.empty()) {
    r.fail("name", "'" + c.name + "' cannot be a file name: " + why);
  }
  const json* data = r.get("data");
  if (!data) r.fail("data", "is required");
  c.data = parse_data(*data, where);
  if (const json* s = r.get("sets")) c.sets = parse_sets(*s, where);
  r.object("training", c.training);
  if (c.training.contains("data") && c.training["data"].is_object()) {
    for (const char* owned : {"dataroot", "version", "train_split", "val_split"}) {
      if (c.training["data"].contains(owned)) {
        r.fail(std::string("training.data.") + owned, "is set by the experiment from its data section");
      }
    }
  }
  if (c.training.contains("model") && c.training["model"].is_object()) {
    for (const char* owned : {"kind", "trajectory_set", "num_modes", "dynamic_anchors"}) {
      if (c.training["model"].contains(owned)) {
        r.fail(std::string("training.model.") + owned, "is set per model entry (kind, set, num_modes)");
      }
    }
  }
  if (const json* e = r.get("evaluation")) c.evaluation = parse_evaluation(*e, where);
  const json* models = r.get("models");
  if (!models || !models->is_array() || models->empty()) r.fail("models", "is required: a non-empty array of models");
  const std::vector<SetSpec> specs = set_specs(c.sets);
  for (std::size_t i = 0; i < models->size(); ++i) {
    const std::string path = "models[" + std::to_string(i) + "]";
    ModelEntry m = parse_model((*models)[i], where, path);
    if (c.find_model(m.name)) throw InputError(located(where, path + ".name: '" + m.name + "' is used twice"));
    if (!m.set.empty()) {
      const bool known = std::any_of(specs.begin(), specs.end(), [&](const SetSpec& s) { return s.name == m.set; });
      if (!known) {
        std::string list;
        for (const SetSpec& s : specs) list += (list.empty() ? "" : ", ") + s.name;
        throw InputError(located(where, path + ".set: '" + m.set + "' is not a set of the sets section (" +
                                            (list.empty() ? "none configured" : list) + ")"));
      }
    }
    c.models.push_back(std::move(m));
  }
  for (const std::string& n : c.evaluation.example_models) {
    if (!c.find_model(n)) {
      throw InputError(located(where, "evaluation.example_models: '" + n + "' is not a configured model"));
    }
  }
  r.finish();
  return c;
}

ExperimentConfig load_experiment_config(const std::filesystem::path& path) {
  return parse_experiment_config(io::read_json_file(path), path.string());
}

json to_json(const DataConfig& d) {
  json j = {{"source", d.source}, {"version", d.version}, {"train_split", d.train_split}, {"val_split", d.val_split}};
  if (d.source == "synth") {
    j["scenes"] = d.scenes;
    j["seed"] = d.seed;
    j["val_fraction"] = d.val_fraction;
  } else {
    j["dataroot"] = d.dataroot.string();
  }
  return j;
}

json to_json(const ModelEntry& m) {
  return {{"name", m.name}, {"kind", m.kind},       {"set", m.set},         {"num_modes", m.num_modes},
          {"model", m.model}, {"training", m.training}, {"label", m.label}};
}

json to_json(const EvaluationConfig& e) {
  return {{"max_samples", e.max_samples}, {"hit_k_max", e.hit_k_max}, {"hit_distance_m", e.hit_distance_m},
          {"top_modes", e.top_modes},     {"off_road", e.off_road}};
}

}  // namespace covernet::experiment
