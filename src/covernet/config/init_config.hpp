#pragma once
// The "init" block of a training config (docs/training.md, "Fine-tuning (init)"): start a
// fresh run from another run's checkpoint rather than from random weights, e.g. a model
// pretrained on the built-in world fine-tuned on nuScenes. Torch-free, like the rest of
// the config; train/init_weights.hpp does the loading.
//
//   "init": {"checkpoint": "pretrain/best.pt", "load": "all" | "backbone",
//            "freeze": "none" | "backbone" | ["backbone.conv1", "backbone.layer1", ...],
//            "head": "reinit" | "error"}

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/config/json_reader.hpp"

namespace covernet::config {

// What is taken from the checkpoint: every tensor the two models share (the set-dependent
// head too when it fits), or the backbone's only (fc1 and fc2 stay freshly initialised).
enum class InitLoad { kAll, kBackbone };
// A set-dependent head that does not fit (CoverNet's logits over another set, MTP's or
// MultiPath's other mode count, the same size over other elements): left freshly
// initialised and reported, or refused.
enum class InitHead { kReinit, kError };

struct InitConfig {
  std::filesystem::path checkpoint;  // empty: no init (random weights, as always)
  InitLoad load = InitLoad::kAll;
  // Parameter-name prefixes whose parameters are not trained (requires_grad false, not
  // given to the optimiser; BatchNorm layers under them stay in eval mode). A prefix
  // matches a name equal to it or starting with it and a dot. Empty: nothing frozen.
  std::vector<std::string> freeze;
  InitHead head = InitHead::kReinit;

  bool enabled() const { return !checkpoint.empty(); }
  // Whether `name` (a dotted parameter or module name) lies under a frozen prefix.
  bool frozen(const std::string& name) const;
  // Empty when valid, else "init.<field> = <value>: <rule>".
  std::string validate() const;
};

// The "init" object over `init` (strict). "checkpoint" is required in it.
void read_init_fields(ObjectReader& reader, InitConfig& init);
nlohmann::json to_json(const InitConfig& init);

std::string_view name(InitLoad load);
std::string_view name(InitHead head);

}  // namespace covernet::config
