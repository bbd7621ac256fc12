#include "covernet/experiment/config.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>

#include "covernet/config/json_reader.hpp"
#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/io/json_file.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"

namespace covernet::experiment {

using config::ObjectReader;
using nlohmann::json;

namespace {

constexpr const char* kDataOwned[] = {"dataroot",   "version", "train_split", "val_split",
                                      "select_split", "allow_selection_on_eval_split", "splits"};
constexpr const char* kModelOwned[] = {"kind", "trajectory_set", "num_modes", "dynamic_anchors"};

// select_split: as given; else train_val where the fitted split is train (the synthetic
// world and the challenge hold train_val out of train); else val_split when the config
// allows selecting on it; else refused, saying how to fix it.
void read_select_split(ObjectReader& r, DataConfig& d) {
  if (r.has("select_split")) {
    r.string("select_split", d.select_split);
    if (d.select_split.empty()) r.fail("select_split", "must not be empty");
    return;
  }
  r.get("select_split");
  if (d.train_split == "train") {
    d.select_split = "train_val";
  } else if (d.allow_selection_on_eval_split) {
    d.select_split = d.val_split;
  } else {
    r.fail("select_split", "is required: the split the best epoch is picked on, held out of train_split '" +
                               d.train_split + "' and apart from val_split '" + d.val_split +
                               "' (define one in data.splits, docs/experiment.md), or set "
                               "allow_selection_on_eval_split to true to select on val_split");
  }
}

// The roles' overlaps, as far as they are known now: for nuScenes, the challenge's scene
// lists (and splits derived from them, whose scenes are checked here too); the data
// stage checks again against the dataroot's own lists.
void check_split_roles(ObjectReader& r, const DataConfig& d) {
  const config::SplitRoles roles = d.split_roles();
  const config::SceneResolver resolve = d.source == DataSource::kNuScenes ? config::official_scene_resolver(d.splits)
                                                                         : config::names_only_resolver();
  if (const config::SplitProblem p = config::split_roles_problem(roles, resolve); !p.empty()) r.fail(p.field, p.what);
  for (const config::DerivedSplit& s : d.splits) resolve(s.name);  // a derived split's unknown scene
}

DataConfig parse_data(ObjectReader& r) {
  DataConfig d;
  r.require("source", "synth or nuscenes");
  r.enumeration("source", d.source);
  if (d.source == DataSource::kSynth) {
    r.integer("scenes", d.scenes, 1);
    long long seed = 0;  // at most 2^63 - 1, as every integer the file format promises
    r.integer("seed", seed, 0);
    d.seed = static_cast<std::uint64_t>(seed);
    r.number("val_fraction", d.val_fraction, 0.0, /*min_exclusive=*/true);
    if (d.val_fraction >= 1.0) r.fail("val_fraction", format_number(d.val_fraction) + " must be < 1");
    r.number("select_fraction", d.select_fraction, 0.0, /*min_exclusive=*/true);
    if (d.select_fraction >= 1.0) r.fail("select_fraction", format_number(d.select_fraction) + " must be < 1");
    if (d.scenes < 3) {
      r.fail("scenes", std::to_string(d.scenes) + ": a train, a train_val (selection) and a val scene need >= 3");
    }
    d.version = "v1.0-synth";
    r.string("version", d.version);
  } else {
    r.path("dataroot", d.dataroot);
    r.require("version", "a string, e.g. v1.0-mini");
    r.string("version", d.version);
  }
  config::read_derived_splits(r, d.splits);
  r.string("train_split", d.train_split);
  r.string("val_split", d.val_split);
  r.boolean("allow_selection_on_eval_split", d.allow_selection_on_eval_split);
  read_select_split(r, d);
  if (d.train_split.empty()) r.fail("train_split", "must not be empty");
  if (d.val_split.empty()) r.fail("val_split", "must not be empty");
  safe_file_stem(d.version, "data.version", r.where());
  check_split_roles(r, d);
  r.finish();
  return d;
}

SetsConfig parse_sets(ObjectReader& r) {
  SetsConfig s;
  r.numbers("fixed_epsilons_m", s.fixed_epsilons_m);
  r.integers("fixed_sizes", s.fixed_sizes, 1, 100000);
  r.numbers("dynamic_epsilons_m", s.dynamic_epsilons_m);
  r.integers("dynamic_sizes", s.dynamic_sizes, 1, 100000);
  r.number("dynamic_sizes_epsilon_m", s.dynamic_sizes_epsilon_m, 0.0, /*min_exclusive=*/true);
  r.numbers("hybrid_epsilons_m", s.hybrid_epsilons_m);
  r.boolean("hybrid_keep_redundant", s.hybrid_keep_redundant);
  r.numbers("speed_epsilons_m", s.speed_epsilons_m);
  if (std::optional<ObjectReader> sp = r.object("speed")) {
    sp->string("family", s.speed.family);
    sp->boolean("mirror", s.speed.augment.mirror);
    sp->numbers("scales", s.speed.augment.scales);
    // Rotations may be negative: a list of finite numbers, checked with the rest below.
    if (const nlohmann::json* rot = sp->get("rotations_deg")) {
      if (!rot->is_array()) sp->fail("rotations_deg", "expected an array of degrees, got " + io::json_excerpt(*rot));
      for (const nlohmann::json& v : *rot) {
        if (!v.is_number()) sp->fail("rotations_deg", "expected numbers, got " + io::json_excerpt(v));
        s.speed.augment.rotations_deg.push_back(v.get<double>());
      }
    }
    sp->integer("min_gain", s.speed.min_gain, 1);
    sp->integer("refine", s.speed.refine, 0);
    // The library's own rules (a spelling it knows, augmentation it can do, min_gain only
    // where it applies), as `covernet trajset speed` checks them.
    const std::optional<trajset::BinFamily> family = trajset::parse_bin_family(s.speed.family);
    if (!family) sp->fail("family", "'" + s.speed.family + "' is not one of fixed, hybrid");
    if (const std::string p = s.speed.augment.validate(); !p.empty()) sp->fail("augment", p);
    trajset::SpeedConditionedOptions o;
    o.family = *family;
    o.min_gain = s.speed.min_gain;
    o.refine_iterations = s.speed.refine;
    // The message starts with the library's field name; the config's is "refine" there.
    if (const std::string p = o.validate(); !p.empty()) {
      sp->fail(p.rfind("refine_iterations", 0) == 0 ? "refine" : "min_gain", p);
    }
    sp->finish();
  }
  r.numbers("curve_epsilons_m", s.curve_epsilons_m);
  r.numbers("coverage_epsilons_m", s.coverage_epsilons_m);
  r.numbers("picture_speeds_mps", s.picture_speeds_mps, /*allow_zero=*/true);
  r.string("control_grid", s.control_grid);
  if (const nlohmann::json* files = r.get("files")) {
    if (!files->is_array()) r.fail("files", "expected an array of {\"name\": ..., \"path\": ...}, got " + io::json_excerpt(*files));
    for (std::size_t i = 0; i < files->size(); ++i) {
      ObjectReader f((*files)[i], r.where(), r.path_of("files[" + std::to_string(i) + "]"));
      SetFileEntry e;
      f.require("name", "a string: the set's name in the study");
      f.string("name", e.name);
      f.require("path", "a string: a .pkl, .npy or set .json file");
      f.path("path", e.path);
      if (const std::string why = unsafe_file_stem_reason(e.name); !why.empty()) {
        f.fail("name", "'" + e.name + "' cannot be a file name: " + why);
      }
      if (e.path.empty()) f.fail("path", "must not be empty");
      f.finish();
      s.files.push_back(std::move(e));
    }
  }
  if (s.coverage_epsilons_m.empty()) r.fail("coverage_epsilons_m", "needs at least one epsilon");
  {
    std::vector<std::string> names;
    for (const SetSpec& spec : set_specs(s)) {
      if (std::find(names.begin(), names.end(), spec.name) != names.end()) {
        r.fail("files", "set name '" + spec.name + "' is used twice");
      }
      names.push_back(spec.name);
    }
  }
  r.finish();
  return s;
}

EvaluationConfig parse_evaluation(ObjectReader& r) {
  EvaluationConfig e;
  r.integer("max_samples", e.max_samples, 0);
  r.integer("hit_k_max", e.hit_k_max, 1);
  r.number("hit_distance_m", e.hit_distance_m, 0.0, /*min_exclusive=*/true);
  r.integer("top_modes", e.top_modes, 1);
  if (e.top_modes > 25) r.fail("top_modes", std::to_string(e.top_modes) + " must be <= 25 (the challenge's limit)");
  if (e.hit_k_max > e.top_modes) {
    r.fail("hit_k_max", std::to_string(e.hit_k_max) + " must be <= top_modes (" + std::to_string(e.top_modes) + ")");
  }
  r.boolean("off_road", e.off_road);
  r.boolean("on_road_first", e.on_road_first);
  if (e.on_road_first && !e.off_road) {
    r.fail("on_road_first", "needs \"off_road\": true (it tests the modes on the map's drivable area)");
  }
  r.integer("examples", e.examples, 0);
  if (e.examples > 8) r.fail("examples", std::to_string(e.examples) + " must be <= 8");
  r.strings("example_models", e.example_models);
  r.finish();
  return e;
}

// The fields of a training block that the experiment sets itself, refused when a block
// sets them (`json` is the block as written, `path` where it sits).
void refuse_owned_fields(const ObjectReader& r, const json& block, const std::string& key, const char* why) {
  if (block.contains("init")) {
    r.fail(key + ".init", "is set by a model entry's init_from (another entry's trained best.pt), docs/experiment.md");
  }
  if (block.contains("data") && block["data"].is_object()) {
    for (const char* owned : kDataOwned) {
      if (block["data"].contains(owned)) {
        r.fail(key + ".data." + owned, "is set by the experiment from its data section");
      }
    }
  }
  if (block.contains("model") && block["model"].is_object()) {
    for (const char* owned : kModelOwned) {
      if (block["model"].contains(owned)) r.fail(key + ".model." + owned, why);
    }
  }
}

// "seeds" of a training block: distinct seeds, at least one, not next to "seed" (which
// would say a different thing).
void read_seeds(ObjectReader& r, std::vector<std::uint64_t>& out) {
  if (!r.has("seeds")) return;
  if (r.has("seed")) r.fail("seeds", "give one of \"seed\" (one run) and \"seeds\" (one run per seed)");
  std::vector<int> seeds;
  r.integers("seeds", seeds, 0, std::numeric_limits<int>::max());
  if (seeds.empty()) r.fail("seeds", "must list at least one seed");
  out.assign(seeds.begin(), seeds.end());
}

// The training section: config::TrainConfig fields laid over its defaults, and its seeds.
config::TrainConfig parse_training_defaults(ObjectReader& top, std::vector<std::uint64_t>& seeds) {
  config::TrainConfig t;
  if (const json* block = top.get("training")) {
    if (!block->is_object()) top.fail("training", "expected a JSON object, got " + io::json_excerpt(*block));
    refuse_owned_fields(top, *block, "training", "is set per model entry (kind, set, num_modes)");
    ObjectReader r(*block, top.where(), top.path_of("training"));
    read_seeds(r, seeds);
    config::read_train_fields(r, t);
    r.finish();
  }
  return t;
}

// Whether a training block as written gives the model's input size (else the raster's).
bool gives_input_size(const json* block) {
  return block && block->is_object() && block->contains("model") && (*block)["model"].is_object() &&
         ((*block)["model"].contains("input_rows") || (*block)["model"].contains("input_cols"));
}

// A learned entry's typed training config: the defaults, the entry's "training" and
// "model" objects over them, then what the entry and the study own; validated now, so
// that a typo in any model's block fails when the config loads.
void read_learned_training(ObjectReader& r, ModelEntry& m, const ExperimentConfig& c, const SetSpec* spec,
                           const json* defaults_block) {
  m.training = c.training;
  m.seeds = c.training_seeds;
  const json* training = r.get("training");
  const json* model = r.get("model");
  if (training) {
    if (!training->is_object()) r.fail("training", "expected a JSON object, got " + io::json_excerpt(*training));
    refuse_owned_fields(r, *training, "training", "is set by the experiment from the entry's kind/set/num_modes");
    ObjectReader t(*training, r.where(), r.path_of("training"));
    // The entry's own "seeds" or "seed" replaces the section's seeds.
    if (t.has("seed")) m.seeds.clear();
    read_seeds(t, m.seeds);
    config::read_train_fields(t, m.training);
    t.finish();
  }
  if (model) {
    if (!model->is_object()) r.fail("model", "expected a JSON object, got " + io::json_excerpt(*model));
    for (const char* owned : kModelOwned) {
      if (model->contains(owned)) r.fail(std::string("model.") + owned, "is set by the experiment from the entry's kind/set/num_modes");
    }
    ObjectReader mr(*model, r.where(), r.path_of("model"));
    config::read_model_fields(mr, m.training.model);
    mr.finish();
  }
  config::ModelConfig& mc = m.training.model;
  mc.kind = *config::learned_kind(m.kind);
  if (m.kind == PredictorKind::kMtp) mc.num_modes = m.num_modes;
  if (spec) {
    mc.trajectory_set = spec->file();
    mc.dynamic_anchors = m.kind == PredictorKind::kMultiPath && spec->kind != SetKind::kFixed;
  }
  // The model's input size follows the raster unless a block gives it.
  const bool sized = gives_input_size(defaults_block) || gives_input_size(training) ||
                     (model && (model->contains("input_rows") || model->contains("input_cols")));
  if (!sized && m.training.raster.validate().empty()) {
    mc.input_rows = m.training.raster.rows();
    mc.input_cols = m.training.raster.cols();
  }
  // The entry's own world (relative to RUN_DIR until the train stage makes it absolute),
  // else the study's data.
  const DataConfig& d = m.data ? *m.data : c.data;
  m.training.dataroot = m.data ? std::filesystem::path("data/models/" + m.name + "/world") : c.data.dataroot;
  m.training.version = d.version;
  m.training.train_split = d.train_split;
  m.training.select_split = d.select_split;
  m.training.val_split = d.val_split;
  m.training.allow_selection_on_eval_split = d.allow_selection_on_eval_split;
  m.training.splits = d.splits;
  if (const std::string problem = m.training.validate(); !problem.empty()) {
    r.fail("", "'" + m.name + "': training (the training section with this entry's training and model): " + problem);
  }
}

DataConfig parse_entry_data(ObjectReader& r);
void read_init_from(ObjectReader& r, ModelEntry& m);

ModelEntry parse_model(ObjectReader& r, const ExperimentConfig& c, const std::vector<SetSpec>& specs,
                       const json* defaults_block) {
  ModelEntry m;
  r.require("name", "a string");
  r.string("name", m.name);
  if (const std::string why = unsafe_file_stem_reason(m.name); !why.empty()) {
    r.fail("name", "'" + m.name + "' cannot be a file name: " + why);
  }
  if (c.find_model(m.name)) r.fail("name", "'" + m.name + "' is used twice");
  r.require("kind", "a string");
  r.enumeration("kind", m.kind);
  r.string("set", m.set);
  r.integer("num_modes", m.num_modes, 1);
  r.string("label", m.label);
  const std::string kind(config::name(m.kind));
  const SetSpec* spec = nullptr;
  if (m.kind == PredictorKind::kCoverNet || m.kind == PredictorKind::kMultiPath) {
    if (m.set.empty()) r.fail("set", "is required for kind " + kind + " (a set of the sets section, e.g. fixed_eps4)");
    if (r.has("num_modes")) r.fail("num_modes", "is given by the set for kind " + kind);
    const auto it = std::find_if(specs.begin(), specs.end(), [&](const SetSpec& s) { return s.name == m.set; });
    if (it == specs.end()) {
      std::string list;
      for (const SetSpec& s : specs) list += (list.empty() ? "" : ", ") + s.name;
      r.fail("set", "'" + m.set + "' is not a set of the sets section (" + (list.empty() ? "none configured" : list) + ")");
    }
    spec = &*it;
  } else if (m.kind == PredictorKind::kMtp) {
    if (m.num_modes < 1) r.fail("num_modes", "is required for kind mtp (1, 3, 16, 64 in the paper)");
    if (!m.set.empty()) r.fail("set", "is not used by kind mtp");
  } else {
    if (!m.set.empty()) r.fail("set", "is not used by the physics baseline " + kind);
    if (r.has("num_modes")) r.fail("num_modes", "is not used by the physics baseline " + kind);
    for (const char* key : {"model", "training"}) {
      if (r.has(key)) r.fail(key, "is not used by the physics baseline " + kind);
    }
  }
  if (!m.learned()) {
    for (const char* key : {"init_from", "data"}) {
      if (r.has(key)) r.fail(key, "is not used by the physics baseline " + kind);
    }
  }
  if (m.learned() && r.has("data")) m.data = parse_entry_data(r);
  if (m.learned()) read_learned_training(r, m, c, spec, defaults_block);
  if (m.learned() && r.has("init_from")) read_init_from(r, m);
  r.finish();
  return m;
}

// An entry's own data: a built-in world (the data section's synth fields and rules).
DataConfig parse_entry_data(ObjectReader& r) {
  const json* block = r.get("data");
  if (!block->is_object()) r.fail("data", "expected a JSON object, got " + io::json_excerpt(*block));
  if (block->contains("source") && (*block)["source"] != "synth") {
    r.fail("data.source", io::json_excerpt((*block)["source"]) +
                              ": an entry's own data is a built-in world (\"synth\"); the study's data section "
                              "names the real dataroot");
  }
  ObjectReader d(*block, r.where(), r.path_of("data"));
  return parse_data(d);
}

// "init_from": "<entry>" or {"model": "<entry>", "load": ..., "freeze": ..., "head": ...}
// (config/init_config.hpp's fields; the checkpoint is the other entry's best.pt). Checked
// against the other entries once all are read (check_init_from).
void read_init_from(ObjectReader& r, ModelEntry& m) {
  const json* v = r.get("init_from");
  json block;
  if (v->is_string()) {
    block = json::object();
    m.init_from = v->get<std::string>();
  } else if (v->is_object()) {
    block = *v;
    if (!block.contains("model") || !block["model"].is_string()) {
      r.fail("init_from.model", "is required: the name of the entry to start from");
    }
    if (block.contains("checkpoint")) {
      r.fail("init_from.checkpoint", "is the other entry's best.pt, found by the experiment; name the entry in model");
    }
    m.init_from = block["model"].get<std::string>();
    block.erase("model");
  } else {
    r.fail("init_from", "expected an entry's name or {\"model\": name, \"load\", \"freeze\", \"head\"}, got " +
                            io::json_excerpt(*v));
  }
  if (m.init_from.empty()) r.fail("init_from", "must name a model entry");
  block["checkpoint"] = init_checkpoint_of(m.init_from, std::nullopt);  // per run: Experiment::train_config
  ObjectReader i(block, r.where(), r.path_of("init_from"));
  config::read_init_fields(i, m.training.init);
  i.finish();
  if (const std::string problem = m.training.init.validate(); !problem.empty()) r.fail("init_from", problem);
}

// Every init_from against the entries it names: one that exists and is learned, of the
// same backbone (and kind, unless only the backbone is loaded), with a run for every
// run of the entry, and no cycle.
void check_init_from(const ObjectReader& top, const ExperimentConfig& c) {
  for (std::size_t i = 0; i < c.models.size(); ++i) {
    const ModelEntry& m = c.models[i];
    if (m.init_from.empty()) continue;
    const std::string field = "models[" + std::to_string(i) + "].init_from";
    const ModelEntry* from = c.find_model(m.init_from);
    if (from == &m) top.fail(field, "'" + m.init_from + "' is this entry: a model cannot start from itself");
    if (!from) {
      std::string list;
      for (const ModelEntry& o : c.models) {
        if (o.learned() && &o != &m) list += (list.empty() ? "" : ", ") + o.name;
      }
      top.fail(field, "'" + m.init_from + "' is not a model entry of this config (learned entries: " +
                          (list.empty() ? "none" : list) + ")");
    }
    if (!from->learned()) {
      top.fail(field, "'" + from->name + "' is the physics baseline " + std::string(config::name(from->kind)) +
                          ": it has no weights to start from");
    }
    const config::ModelConfig &mm = m.training.model, &fm = from->training.model;
    if (mm.backbone != fm.backbone) {
      top.fail(field, "'" + from->name + "' has backbone " + std::string(config::name(fm.backbone)) +
                          ", this entry " + std::string(config::name(mm.backbone)) + " (init needs the same backbone)");
    }
    if (m.training.init.load == config::InitLoad::kAll && m.kind != from->kind) {
      top.fail(field, "'" + from->name + "' is of kind " + std::string(config::name(from->kind)) + ", this entry of kind " +
                          std::string(config::name(m.kind)) +
                          " (the whole model needs the same kind; {\"model\": ..., \"load\": \"backbone\"} "
                          "takes the backbone only)");
    }
    if (!from->seeds.empty()) {
      std::vector<std::uint64_t> runs = m.seeds;
      if (runs.empty()) runs.push_back(m.training.seed);
      for (std::uint64_t s : runs) {
        if (std::find(from->seeds.begin(), from->seeds.end(), s) != from->seeds.end()) continue;
        std::string list;
        for (std::uint64_t f : from->seeds) list += (list.empty() ? "" : ", ") + std::to_string(f);
        top.fail(field, "seed " + std::to_string(s) + " of this entry has no run of '" + from->name +
                            "' to start from (its seeds: " + list + "; each seed fine-tunes the same seed's run)");
      }
    }
    // A chain that comes back: a -> b -> ... -> a.
    // A cycle not through m is reported at one of its own entries.
    std::string chain = m.name;
    const ModelEntry* e = from;
    for (std::size_t steps = 0; e && steps <= c.models.size(); ++steps) {
      chain += " -> " + e->name;
      if (e == &m) top.fail(field, "'" + m.init_from + "' starts a cycle: " + chain);
      e = e->init_from.empty() ? nullptr : c.find_model(e->init_from);
    }
  }
}

}  // namespace

config::SplitRoles DataConfig::split_roles() const {
  config::SplitRoles roles;
  roles.train = train_split;
  roles.select = select_split;
  roles.eval = val_split;
  roles.allow_selection_on_eval = allow_selection_on_eval_split;
  return roles;
}

const ModelEntry* ExperimentConfig::find_model(const std::string& model_name) const {
  for (const ModelEntry& m : models) {
    if (m.name == model_name) return &m;
  }
  return nullptr;
}

std::string init_checkpoint_of(const std::string& source, std::optional<std::uint64_t> seed) {
  return "models/" + source + (seed ? "/seed" + std::to_string(*seed) : std::string()) + "/train/best.pt";
}

std::optional<std::uint64_t> init_source_run(const ModelEntry& source, std::optional<std::uint64_t> seed,
                                             std::uint64_t single_seed) {
  if (source.seeds.empty()) return std::nullopt;
  return seed ? *seed : single_seed;
}

std::string format_number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

std::string SetSpec::file() const { return "sets/" + name + (kind == SetKind::kFixed ? ".npy" : ".json"); }

std::vector<SetSpec> set_specs(const SetsConfig& sets) {
  std::vector<SetSpec> out;
  for (double e : sets.fixed_epsilons_m) out.push_back({"fixed_eps" + format_number(e), SetKind::kFixed, e, 0, {}});
  for (int k : sets.fixed_sizes) out.push_back({"fixed_k" + std::to_string(k), SetKind::kFixed, 0.0, k, {}});
  for (double e : sets.dynamic_epsilons_m) out.push_back({"dynamic_eps" + format_number(e), SetKind::kDynamic, e, 0, {}});
  for (int k : sets.dynamic_sizes) {
    out.push_back({"dynamic_k" + std::to_string(k), SetKind::kDynamic, sets.dynamic_sizes_epsilon_m, k, {}});
  }
  for (double e : sets.hybrid_epsilons_m) out.push_back({"hybrid_eps" + format_number(e), SetKind::kHybrid, e, 0, {}});
  for (double e : sets.speed_epsilons_m) {
    out.push_back({"speed_eps" + format_number(e), SetKind::kDynamic, e, 0, {}, /*speed_conditioned=*/true});
  }
  for (const SetFileEntry& f : sets.files) {
    // A set JSON is dynamic or hybrid (the file says which); anything else a fixed set.
    const bool json_file = f.path.extension() == ".json";
    out.push_back({f.name, json_file ? SetKind::kDynamic : SetKind::kFixed, 0.0, 0, f.path});
  }
  return out;
}

ExperimentConfig parse_experiment_config(const json& j, const std::string& where) {
  ObjectReader top(j, where);
  ExperimentConfig c;
  c.source = where;
  top.string("name", c.name);
  if (const std::string why = unsafe_file_stem_reason(c.name); !why.empty()) {
    top.fail("name", "'" + c.name + "' cannot be a file name: " + why);
  }
  top.require("data", "a JSON object with the data's source");
  if (auto data = top.object("data")) c.data = parse_data(*data);
  if (auto sets = top.object("sets")) c.sets = parse_sets(*sets);
  const json* defaults_block = j.contains("training") ? &j["training"] : nullptr;
  c.training = parse_training_defaults(top, c.training_seeds);
  if (auto evaluation = top.object("evaluation")) c.evaluation = parse_evaluation(*evaluation);
  const json* models = top.get("models");
  if (!models || !models->is_array() || models->empty()) top.fail("models", "is required: a non-empty array of models");
  const std::vector<SetSpec> specs = set_specs(c.sets);
  for (std::size_t i = 0; i < models->size(); ++i) {
    ObjectReader r((*models)[i], where, "models[" + std::to_string(i) + "]");
    ModelEntry m = parse_model(r, c, specs, defaults_block);
    c.models.push_back(std::move(m));
  }
  check_init_from(top, c);
  for (const std::string& n : c.evaluation.example_models) {
    if (!c.find_model(n)) top.fail("evaluation.example_models", "'" + n + "' is not a configured model");
  }
  top.finish();
  return c;
}

ExperimentConfig load_experiment_config(const std::filesystem::path& path) {
  return parse_experiment_config(io::read_json_file(path), path.string());
}

json to_json(const DataConfig& d) {
  json j = {{"source", std::string(config::name(d.source))},
            {"version", d.version},
            {"train_split", d.train_split},
            {"select_split", d.select_split},
            {"val_split", d.val_split},
            {"allow_selection_on_eval_split", d.allow_selection_on_eval_split},
            {"splits", config::to_json(d.splits)}};
  if (d.source == DataSource::kSynth) {
    j["scenes"] = d.scenes;
    j["seed"] = d.seed;
    j["val_fraction"] = d.val_fraction;
    j["select_fraction"] = d.select_fraction;
  } else {
    j["dataroot"] = d.dataroot.string();
  }
  return j;
}

json to_json(const ModelEntry& m) {
  json j = {{"name", m.name}, {"kind", std::string(config::name(m.kind))}, {"set", m.set},
            {"num_modes", m.num_modes}, {"label", m.label}};
  if (m.learned()) {
    j["training"] = config::to_json(m.training);
    if (!m.seeds.empty()) j["seeds"] = m.seeds;  // absent for one run: the hashes of such runs stay
    if (!m.init_from.empty()) j["init_from"] = m.init_from;  // absent, as "seeds", when not used
    if (m.data) j["data"] = to_json(*m.data);
  }
  return j;
}

json to_json(const EvaluationConfig& e) {
  json j = {{"max_samples", e.max_samples}, {"hit_k_max", e.hit_k_max}, {"hit_distance_m", e.hit_distance_m},
            {"top_modes", e.top_modes},     {"off_road", e.off_road}};
  if (e.on_road_first) j["on_road_first"] = true;  // absent when off: earlier runs' stages stay valid
  return j;
}

json to_json(const SpeedSetsConfig& s) {
  json j = {{"family", s.family},
            {"mirror", s.augment.mirror},
            {"scales", s.augment.scales},
            {"rotations_deg", s.augment.rotations_deg},
            {"min_gain", s.min_gain}};
  // Written only when on, so that the stage hashes of earlier RUN_DIRs stay valid.
  if (s.refine > 0) j["refine"] = s.refine;
  return j;
}

json to_json(const SetsConfig& s) {
  return {{"fixed_epsilons_m", s.fixed_epsilons_m},
          {"fixed_sizes", s.fixed_sizes},
          {"dynamic_epsilons_m", s.dynamic_epsilons_m},
          {"dynamic_sizes", s.dynamic_sizes},
          {"dynamic_sizes_epsilon_m", s.dynamic_sizes_epsilon_m},
          {"hybrid_epsilons_m", s.hybrid_epsilons_m},
          {"hybrid_keep_redundant", s.hybrid_keep_redundant},
          {"speed_epsilons_m", s.speed_epsilons_m},
          {"speed", to_json(s.speed)},
          {"curve_epsilons_m", s.curve_epsilons_m},
          {"coverage_epsilons_m", s.coverage_epsilons_m},
          {"picture_speeds_mps", s.picture_speeds_mps},
          {"control_grid", s.control_grid},
          {"files", [&] {
             nlohmann::json files = nlohmann::json::array();
             for (const SetFileEntry& f : s.files) files.push_back({{"name", f.name}, {"path", f.path.string()}});
             return files;
           }()}};
}

json to_json(const ExperimentConfig& c) {
  json models = json::array();
  for (const ModelEntry& m : c.models) models.push_back(to_json(m));
  json evaluation = to_json(c.evaluation);
  evaluation["examples"] = c.evaluation.examples;
  evaluation["example_models"] = c.evaluation.example_models;
  return {{"source", c.source},           {"name", c.name},     {"data", to_json(c.data)},
          {"sets", to_json(c.sets)},      {"models", models},   {"training", config::to_json(c.training)},
          {"training_seeds", c.training_seeds},
          {"evaluation", evaluation}};
}

}  // namespace covernet::experiment
