#include "covernet/data/nuscenes/split.hpp"

#include <algorithm>
#include <nlohmann/json.hpp>

#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/token.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"

namespace covernet::data::nuscenes {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::size_t kNumInTrainVal = 200;  // the devkit's NUM_IN_TRAIN_VAL

fs::path prediction_dir(const fs::path& dataroot) { return dataroot / "maps" / "prediction"; }

json parse_json_file(const fs::path& path) {
  const std::string text = io::read_file(path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(located(path.string(), "malformed JSON near byte " + std::to_string(e.byte)));
  } catch (const json::out_of_range& e) {
    throw InputError(located(path.string(), io::json_number_overflow_message(text, e)));
  }
}

// splits.json as {name: [scenes]}, or an empty object when the file is absent.
json custom_splits(const fs::path& dataroot) {
  const fs::path path = prediction_dir(dataroot) / "splits.json";
  if (!fs::exists(path)) return json::object();
  json splits = parse_json_file(path);
  if (!splits.is_object()) throw InputError(located(path.string(), "expected {split_name: [scene names]}"));
  for (auto it = splits.begin(); it != splits.end(); ++it) {
    const std::string& name = it.key();
    const json& scenes = it.value();
    if (!scenes.is_array()) {
      throw InputError(located(path.string(), "split '" + name + "': expected a list of scene names"));
    }
    for (std::size_t i = 0; i < scenes.size(); ++i) {
      if (!scenes[i].is_string()) {
        throw InputError(located(path.string(), "split '" + name + "': entry " + std::to_string(i) +
                                                    " is not a scene name"));
      }
    }
  }
  return splits;
}

bool is_agent_token(const std::string& s) {
  return s.size() == 65 && s[32] == '_' && Token::parse(std::string_view(s).substr(0, 32)) &&
         Token::parse(std::string_view(s).substr(33));
}

}  // namespace

const std::vector<std::string>& official_prediction_split_names() {
  static const std::vector<std::string> names = {"mini_train", "mini_val", "train", "train_val", "val"};
  return names;
}

std::vector<std::string> available_split_names(const fs::path& dataroot) {
  std::vector<std::string> names = official_prediction_split_names();
  const json custom = custom_splits(dataroot);
  for (auto it = custom.begin(); it != custom.end(); ++it) {
    const std::string& name = it.key();
    if (std::find(names.begin(), names.end(), name) == names.end()) names.push_back(name);
  }
  return names;
}

std::optional<std::vector<std::string>> official_prediction_split_scenes(const std::string& name) {
  if (name == "mini_train") return official_split_scenes(OfficialSceneList::kMiniTrain);
  if (name == "mini_val") return official_split_scenes(OfficialSceneList::kMiniVal);
  if (name == "val") return official_split_scenes(OfficialSceneList::kVal);
  // The devkit's get_prediction_challenge_split: train_val is held out of create_splits_
  // scenes()'s train list (its first NUM_IN_TRAIN_VAL scenes) and the challenge's train
  // is the rest, so that a model can be selected on train_val without having trained on it.
  const auto& train = official_split_scenes(OfficialSceneList::kTrain);
  if (name == "train") return std::vector<std::string>(train.begin() + kNumInTrainVal, train.end());
  if (name == "train_val") return std::vector<std::string>(train.begin(), train.begin() + kNumInTrainVal);
  return std::nullopt;
}

const DerivedSplit* find_derived_split(const DerivedSplits& derived, const std::string& name) {
  for (const DerivedSplit& d : derived) {
    if (d.name == name) return &d;
  }
  return nullptr;
}

std::vector<std::string> derive_scenes(const DerivedSplit& split, const std::vector<std::string>& base) {
  const bool keep = !split.scenes.empty();
  const std::vector<std::string>& named = keep ? split.scenes : split.except_scenes;
  const char* field = keep ? "scenes" : "except_scenes";
  for (std::size_t i = 0; i < named.size(); ++i) {
    if (std::find(base.begin(), base.end(), named[i]) == base.end()) {
      std::string shown;
      for (std::size_t k = 0; k < base.size() && k < 12; ++k) shown += (k ? ", " : "") + base[k];
      if (base.size() > 12) shown += ", ... (" + std::to_string(base.size()) + " scenes)";
      throw InputError(split.defined_at + "." + field + "[" + std::to_string(i) + "]: '" + io::cut_for_message(named[i]) +
                       "' is not a scene of split '" + split.from + "' (" + (shown.empty() ? "no scenes" : shown) + ")");
    }
  }
  std::vector<std::string> out;
  for (const std::string& scene : base) {
    const bool listed = std::find(named.begin(), named.end(), scene) != named.end();
    if (listed == keep) out.push_back(scene);
  }
  if (out.empty()) {
    throw InputError(split.defined_at + ": leaves no scene of split '" + split.from + "'");
  }
  return out;
}

std::vector<std::string> split_scenes(const fs::path& dataroot, const std::string& name,
                                      std::string* source, const DerivedSplits& derived) {
  if (const DerivedSplit* d = find_derived_split(derived, name)) {
    if (find_derived_split(derived, d->from)) {
      throw InputError(d->defined_at + ".from: '" + d->from + "' is itself a derived split; derive from a split of the dataroot");
    }
    if (custom_splits(dataroot).contains(name)) {
      throw InputError(d->defined_at + ": '" + name + "' is also a split of " +
                       (prediction_dir(dataroot) / "splits.json").string() + "; give the derived split another name");
    }
    std::string base_source;
    const std::vector<std::string> base = split_scenes(dataroot, d->from, &base_source);
    if (source) *source = d->defined_at + " (from " + d->from + ", " + base_source + ")";
    return derive_scenes(*d, base);
  }
  const json custom = custom_splits(dataroot);
  if (custom.contains(name)) {
    if (source) *source = (prediction_dir(dataroot) / "splits.json").string();
    return custom.at(name).get<std::vector<std::string>>();
  }
  if (source) *source = "official";
  if (auto official = official_prediction_split_scenes(name)) return *std::move(official);
  std::string known;
  for (const std::string& n : available_split_names(dataroot)) known += (known.empty() ? "" : ", ") + n;
  for (const DerivedSplit& d : derived) known += ", " + d.name;
  throw InputError("split '" + name + "' is unknown: this dataroot offers " + known +
                   " (a dataroot may define more in maps/prediction/splits.json)");
}

std::vector<std::string> shared_scenes(const std::vector<std::string>& a, const std::vector<std::string>& b) {
  std::vector<std::string> sorted_b = b;
  std::sort(sorted_b.begin(), sorted_b.end());
  std::vector<std::string> out;
  for (const std::string& scene : a) {
    if (std::binary_search(sorted_b.begin(), sorted_b.end(), scene)) out.push_back(scene);
  }
  return out;
}

PredictionSplit load_prediction_split(const fs::path& dataroot, const std::string& name,
                                      const DerivedSplits& derived) {
  PredictionSplit split;
  split.name = name;
  split.scenes = split_scenes(dataroot, name, &split.source, derived);
  const fs::path path = prediction_dir(dataroot) / "prediction_scenes.json";
  const json table = parse_json_file(path);
  if (!table.is_object()) {
    throw InputError(located(path.string(), "expected {scene_name: [\"<instance>_<sample>\", ...]}"));
  }
  for (const std::string& scene : split.scenes) {
    const auto it = table.find(scene);
    if (it == table.end()) continue;  // the devkit: prediction_scenes.get(scene, [])
    if (!it->is_array()) {
      throw InputError(located(path.string(), "scene '" + scene + "': expected a list of tokens"));
    }
    for (std::size_t i = 0; i < it->size(); ++i) {
      const json& t = (*it)[i];
      if (!t.is_string() || !is_agent_token(t.get<std::string>())) {
        // Quoted only when a short string: dumping a nested value would recurse (a
        // deeply nested one overflows the stack) and a long one would flood the message.
        const std::string shown = t.is_string() && t.get_ref<const std::string&>().size() <= 80
                                      ? t.dump()
                                      : std::string("(a ") + t.type_name() + ")";
        throw InputError(located(path.string(), "scene '" + scene + "': entry " + std::to_string(i) +
                                                    " " + shown +
                                                    " is not \"<instance>_<sample>\" (32 hex digits each)"));
      }
      split.tokens.push_back(t.get<std::string>());
    }
  }
  return split;
}

}  // namespace covernet::data::nuscenes
