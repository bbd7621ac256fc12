#pragma once
// The splits a config names and the roles they play, shared by the training config's and
// the experiment's data blocks (docs/training.md, docs/experiment.md):
//   train_split   the split a model is fitted on;
//   select_split  the split the best epoch (best.pt) is picked on: model selection;
//   val_split     the split the study reports (evaluation).
// Selecting on the evaluation split makes the reported numbers optimistic (they are
// the best of several looks at the test data), so it is refused unless a config says
// "allow_selection_on_eval_split": true. The fitted and the selection split must not
// share a scene either: a held-out check that saw the training data checks nothing.
//
// A data block may define splits of its own from a dataroot's split:
//   "splits": {"mini_select": {"from": "mini_train", "scenes": ["scene-1077", "scene-1094"]},
//              "mini_fit": {"from": "mini_train", "except_scenes": ["scene-1077", "scene-1094"]}}

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/config/json_reader.hpp"
#include "covernet/data/nuscenes/split.hpp"

namespace covernet::config {

using data::nuscenes::DerivedSplit;
using data::nuscenes::DerivedSplits;

// The "splits" object of `data` (absent: `out` untouched). Strict: each entry has "from"
// and exactly one of "scenes" / "except_scenes", non-empty, no scene twice; a name is a
// safe file stem and not one of the challenge's split names. Each definition's
// defined_at is "<file>: <path>.splits.<name>".
void read_derived_splits(ObjectReader& data, DerivedSplits& out);
nlohmann::json to_json(const DerivedSplits& splits);

struct SplitRoles {
  std::string train, select, eval;  // eval "" when there is none (training alone)
  bool allow_selection_on_eval = false;
  // How the block spells the selection split: a training config without select_split
  // selects on its val_split (what it always did).
  std::string select_field = "select_split";
};

// A split's scenes, or nullopt when they cannot be known yet (a split of a dataroot
// that is not at hand). InputError for a derived split naming an unknown scene.
using SceneResolver = std::function<std::optional<std::vector<std::string>>(const std::string& split)>;

// The scenes of official challenge splits and of splits derived from them, without a
// dataroot (what a config can be checked against when it loads); nullopt otherwise.
SceneResolver official_scene_resolver(const DerivedSplits& derived);
// No scenes at all (nullopt for every split): the roles compared by name only, where no
// scene list can be trusted yet (a dataroot's splits.json may redefine any name).
SceneResolver names_only_resolver();
// The scenes of any split of `dataroot` (data::nuscenes::split_scenes).
SceneResolver dataroot_scene_resolver(const std::filesystem::path& dataroot, const DerivedSplits& derived);

// A problem of the roles: the data block's field at fault ("select_split") and what is
// wrong; empty field: none.
struct SplitProblem {
  std::string field, what;
  bool empty() const { return field.empty(); }
};

// What is wrong with the roles. Refused: a selection split equal
// to, or sharing scenes with, the evaluation split (unless allow_selection_on_eval), and
// a fitted split sharing scenes with the selection split. Scene overlaps are checked
// where `resolve` knows both splits' scenes.
SplitProblem split_roles_problem(const SplitRoles& roles, const SceneResolver& resolve);

}  // namespace covernet::config
