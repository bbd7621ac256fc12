#include "covernet/config/splits.hpp"

#include <algorithm>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"

namespace covernet::config {

namespace ns = data::nuscenes;
using nlohmann::json;

namespace {

// A scene list of a derived split: strings, non-empty, none twice.
void read_scene_list(ObjectReader& r, const char* key, std::vector<std::string>& out) {
  r.strings(key, out);
  if (out.empty()) r.fail(key, "must list at least one scene");
  for (std::size_t i = 0; i < out.size(); ++i) {
    const std::string at = std::string(key) + "[" + std::to_string(i) + "]";
    if (out[i].empty()) r.fail(at, "must not be empty");
    const auto before = out.begin() + static_cast<std::ptrdiff_t>(i);
    if (std::find(out.begin(), before, out[i]) != before) {
      std::string what = "'";  // (not "'" + cut_for_message(...): GCC 12's false -Wrestrict at -O3)
      what += io::cut_for_message(out[i]);
      r.fail(at, what + "' is listed twice");
    }
  }
}

DerivedSplit read_one(const json& value, ObjectReader& splits, const std::string& name) {
  if (const std::string why = unsafe_file_stem_reason(name); !why.empty()) {
    splits.fail(io::cut_for_message(name), "'" + io::cut_for_message(name) + "' cannot be a split name: " + why);
  }
  const auto& official = ns::official_prediction_split_names();
  if (std::find(official.begin(), official.end(), name) != official.end()) {
    splits.fail(name, "'" + name + "' is a split of the challenge already; give the derived split another name");
  }
  ObjectReader r(value, splits.where(), splits.path_of(name));
  DerivedSplit d;
  d.name = name;
  d.defined_at = located(r.where(), r.path());
  r.require("from", "the split it is taken from, e.g. mini_train");
  r.string("from", d.from);
  if (d.from.empty()) r.fail("from", "must not be empty");
  if (d.from == name) r.fail("from", "'" + name + "' cannot be taken from itself");
  const bool keep = r.has("scenes"), drop = r.has("except_scenes");
  if (keep == drop) {
    r.fail(keep ? "except_scenes" : "scenes",
           "give exactly one of \"scenes\" (the scenes kept) and \"except_scenes\" (the scenes left out)");
  }
  if (keep) read_scene_list(r, "scenes", d.scenes);
  if (drop) read_scene_list(r, "except_scenes", d.except_scenes);
  r.finish();
  return d;
}

}  // namespace

void read_derived_splits(ObjectReader& data, DerivedSplits& out) {
  const json* block = data.get("splits");
  if (!block) return;
  if (!block->is_object()) {
    data.fail("splits", "expected {\"<name>\": {\"from\": \"<split>\", \"scenes\": [...]}}, got " + io::json_excerpt(*block));
  }
  ObjectReader splits(*block, data.where(), data.path_of("splits"));
  DerivedSplits parsed;
  for (auto it = block->begin(); it != block->end(); ++it) {
    splits.get(it.key());  // read here, key by key
    parsed.push_back(read_one(it.value(), splits, it.key()));
  }
  for (const DerivedSplit& d : parsed) {
    if (ns::find_derived_split(parsed, d.from)) {
      splits.fail(d.name + ".from", "'" + d.from + "' is itself a derived split; take it from a split of the dataroot");
    }
  }
  splits.finish();
  out = std::move(parsed);
}

json to_json(const DerivedSplits& splits) {
  json out = json::object();
  for (const DerivedSplit& d : splits) {
    json entry = {{"from", d.from}};
    if (!d.scenes.empty()) entry["scenes"] = d.scenes;
    if (!d.except_scenes.empty()) entry["except_scenes"] = d.except_scenes;
    out[d.name] = entry;
  }
  return out;
}

SceneResolver official_scene_resolver(const DerivedSplits& derived) {
  return [derived](const std::string& split) -> std::optional<std::vector<std::string>> {
    if (const DerivedSplit* d = ns::find_derived_split(derived, split)) {
      const auto base = ns::official_prediction_split_scenes(d->from);
      if (!base) return std::nullopt;
      return ns::derive_scenes(*d, *base);
    }
    return ns::official_prediction_split_scenes(split);
  };
}

SceneResolver names_only_resolver() {
  return [](const std::string&) { return std::optional<std::vector<std::string>>(); };
}

SceneResolver dataroot_scene_resolver(const std::filesystem::path& dataroot, const DerivedSplits& derived) {
  return [dataroot, derived](const std::string& split) -> std::optional<std::vector<std::string>> {
    return ns::split_scenes(dataroot, split, nullptr, derived);
  };
}

namespace {

// "shares 2 scenes with <other> (scene-0001, scene-0002)" or "" when none.
std::string overlap(const std::string& a, const std::string& b, const SceneResolver& resolve) {
  const auto scenes_a = resolve(a);
  if (!scenes_a) return "";
  const auto scenes_b = resolve(b);
  if (!scenes_b) return "";
  const std::vector<std::string> shared = ns::shared_scenes(*scenes_a, *scenes_b);
  if (shared.empty()) return "";
  std::string shown;
  for (std::size_t i = 0; i < shared.size() && i < 5; ++i) shown += (i ? ", " : "") + shared[i];
  if (shared.size() > 5) shown += ", ...";
  return "shares " + std::to_string(shared.size()) + " of its " + std::to_string(scenes_a->size()) + " scenes (" +
         shown + ")";
}

}  // namespace

SplitProblem split_roles_problem(const SplitRoles& roles, const SceneResolver& resolve) {
  const std::string allow = " (set allow_selection_on_eval_split to true to do so anyway: the numbers are then "
                            "selected on the data they report)";
  const std::string& sel = roles.select_field;
  if (roles.select == roles.train) {
    return {sel, "'" + roles.select + "' is the train_split too: the best epoch must be picked on scenes "
           "the model was not fitted on"};
  }
  if (const std::string o = overlap(roles.select, roles.train, resolve); !o.empty()) {
    return {sel, "'" + roles.select + "' " + o + " with train_split '" + roles.train + "'"};
  }
  if (roles.eval.empty()) return {};
  if (roles.eval == roles.train) {
    return {"val_split", "'" + roles.eval + "' is the train_split too: evaluate on scenes the model was not fitted on"};
  }
  if (const std::string o = overlap(roles.eval, roles.train, resolve); !o.empty()) {
    return {"val_split", "'" + roles.eval + "' " + o + " with train_split '" + roles.train + "'"};
  }
  if (roles.allow_selection_on_eval) return {};
  if (roles.select == roles.eval) {
    return {sel, "'" + roles.select + "' is the val_split too: the best epoch would be picked on the "
           "evaluation split" + allow};
  }
  if (const std::string o = overlap(roles.select, roles.eval, resolve); !o.empty()) {
    return {sel, "'" + roles.select + "' " + o + " with val_split '" + roles.eval + "'" + allow};
  }
  return {};
}

}  // namespace covernet::config
