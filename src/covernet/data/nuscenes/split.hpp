#pragma once
// Prediction-challenge splits: which "<instance>_<sample>" tokens a split holds.
//
// DIR/maps/prediction/prediction_scenes.json maps a scene name to its tokens
// ({scene_name: ["<instance>_<sample>", ...]}), as the devkit ships it. A split is a
// list of scene names; its tokens are those of its scenes, in scene-list order (a scene
// absent from the file contributes none, as in the devkit).
//
// Where a split's scene list comes from (the rule, in order):
//  1. DIR/maps/prediction/splits.json, when it exists and names the split:
//     {"train": ["scene-a", ...], "val": [...], ...} — any split names. This is how a
//     synthetic dataroot (scene names that are not nuScenes') defines "train"/"val".
//     The devkit ignores this file, so a dataroot carrying it still loads there.
//  2. Otherwise the devkit's get_prediction_challenge_split: mini_train, mini_val, val
//     are create_splits_scenes()'s lists; train is its train list from scene 200 on and
//     train_val its first 200 (NUM_IN_TRAIN_VAL).
//  3. Any other name is an InputError listing the names available.
// A config may also define splits of its own from one of those (DerivedSplit below): a
// subset of a split's scenes, e.g. two of mini_train's eight scenes held out to select
// the best epoch on. Such a name is looked up before the rule above.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace covernet::data::nuscenes {

enum class OfficialSceneList { kTrain, kVal, kTest, kMiniTrain, kMiniVal };

// The devkit's create_splits_scenes() lists (official_splits.cpp, generated).
const std::vector<std::string>& official_split_scenes(OfficialSceneList list);

// The challenge's split names: mini_train, mini_val, train, train_val, val.
const std::vector<std::string>& official_prediction_split_names();

struct PredictionSplit {
  std::string name;
  std::string source;               // "official" or the path of splits.json
  std::vector<std::string> scenes;  // scene names, in order
  std::vector<std::string> tokens;  // "<instance>_<sample>", in order
};

// A split a config defines from another (`from`, a split of the rule above, not itself
// derived): the base split's scenes named in `scenes`, or all of them but those named in
// `except_scenes` (exactly one of the two is given), in the base split's order.
struct DerivedSplit {
  std::string name;
  std::string from;
  std::vector<std::string> scenes;
  std::vector<std::string> except_scenes;
  // Where the definition sits, for messages: "configs/x.json: data.splits.mini_select".
  std::string defined_at;
};
using DerivedSplits = std::vector<DerivedSplit>;

// The definition of `name` in `derived`, nullptr when none.
const DerivedSplit* find_derived_split(const DerivedSplits& derived, const std::string& name);

// The scenes of `split` given its base split's scenes `base` (in base's order).
// InputError "<defined_at>.scenes[i]: 'x' is not a scene of split 'from' (...)" for a
// scene the base does not hold (except_scenes alike), or when nothing is left.
std::vector<std::string> derive_scenes(const DerivedSplit& split, const std::vector<std::string>& base);

// The scene list of an official challenge split (rule 2 alone, no dataroot); nullopt
// for any other name.
std::optional<std::vector<std::string>> official_prediction_split_scenes(const std::string& name);

// The scene list of split `name`: a derived split of `derived`, else the rule above
// (without the tokens).
std::vector<std::string> split_scenes(const std::filesystem::path& dataroot,
                                      const std::string& name, std::string* source = nullptr,
                                      const DerivedSplits& derived = {});

// The split with its tokens. InputError for an unknown split name, a missing or
// malformed prediction_scenes.json / splits.json (naming the file and the scene or
// split), or a token not of the form <32 hex>_<32 hex>.
PredictionSplit load_prediction_split(const std::filesystem::path& dataroot,
                                      const std::string& name, const DerivedSplits& derived = {});

// The scenes of `a` that `b` holds too, in a's order.
std::vector<std::string> shared_scenes(const std::vector<std::string>& a, const std::vector<std::string>& b);

// The split names a dataroot offers: the official ones plus those of splits.json.
std::vector<std::string> available_split_names(const std::filesystem::path& dataroot);

}  // namespace covernet::data::nuscenes
