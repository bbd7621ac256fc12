#pragma once
// The config of one experiment (`covernet experiment --config CONFIG.json`): the paper's
// study (§4, Table 1, Figs. 4-7) as data, trajectory sets, models, training defaults and
// evaluation. JSON, strict: an unknown key or a value of the wrong type or range is an
// InputError naming the file and the field ("configs/demo.json: models[2].kind: ...").
// docs/experiment.md is the reference of every field.
//
//   {"name": "demo",
//    "data": {"source": "synth", "scenes": 24, "seed": 0}
//         or {"source": "nuscenes", "dataroot": "...", "version": "v1.0-mini",
//             "splits": {"mini_select": {"from": "mini_train", "scenes": [...]},
//                        "mini_fit": {"from": "mini_train", "except_scenes": [...]}},
//             "train_split": "mini_fit", "select_split": "mini_select", "val_split": "mini_val"},
//    "sets": {"fixed_epsilons_m": [2, 4, 8], "fixed_sizes": [16, 64],
//             "dynamic_epsilons_m": [3], "dynamic_sizes": [16, 64], "hybrid_epsilons_m": [4],
//             "curve_epsilons_m": [1, 2, 3, 4, 5, 8], ...},
//    "training": { defaults of every learned model: train::TrainConfig's JSON, and
//                  "seeds": [0, 1, 2] for one run per seed instead of one "seed" },
//    "models": [{"name": "covernet_fixed_eps4", "kind": "covernet", "set": "fixed_eps4",
//                "model": {...}, "training": {...}}, ...],
//    "evaluation": {"max_samples": 0, "hit_k_max": 15, ...}}
//
// Trajectory sets are named by what builds them: fixed_eps<E> (greedy cover at E m),
// fixed_k<K> (the greedy cover with at most K elements: the smallest E found by
// bisection, MultiPath's fixed anchors), dynamic_eps<E>, dynamic_k<K> (at most K
// profiles), hybrid_eps<E>, speed_eps<E> (a speed-conditioned set: a cover per speed
// bin, sets.speed says how); E printed as %g ("fixed_eps2.5"). Models name their set.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/config/kinds.hpp"
#include "covernet/config/splits.hpp"
#include "covernet/config/train_config.hpp"
#include "covernet/trajset/augment.hpp"

namespace covernet::experiment {

using config::DataSource;
using config::PredictorKind;
using config::SetKind;

struct DataConfig {
  DataSource source = DataSource::kSynth;
  // synth: the built-in world (synth::SynthOptions), written into RUN_DIR/data/world.
  int scenes = 24;
  std::uint64_t seed = 0;
  double val_fraction = 0.2;
  double select_fraction = 0.2;  // of the scenes not val: the world's train_val split
  // nuscenes: an existing dataroot (overridable on the command line).
  std::filesystem::path dataroot;
  std::string version;  // default: "v1.0-synth" (synth), required for nuscenes
  // The split roles (config/splits.hpp): fitted on, best epoch picked on, reported.
  // select_split defaults to train_val where train_split is train (the challenge's and
  // the synthetic world's held-out part of train); otherwise it must be given.
  std::string train_split = "train", select_split = "train_val", val_split = "val";
  bool allow_selection_on_eval_split = false;
  config::DerivedSplits splits;  // "splits": splits defined from the dataroot's

  config::SplitRoles split_roles() const;  // the three splits, for config/splits.hpp's checks
};

// A set the study reads rather than builds: the published epsilon_{2,4,8}.pkl, any .npy
// [K, T, 2], or a dynamic/hybrid set JSON of `covernet trajset dynamic|hybrid`.
struct SetFileEntry {
  std::string name;            // a safe file stem, unique among the study's sets
  std::filesystem::path path;  // as written (relative to the working directory)
};

// How the speed-conditioned sets speed_eps<E> are built (trajset/speed_conditioned_set.hpp,
// beyond the paper): each speed bin a fixed greedy cover or a joint hybrid, from the train
// futures augmented (trajset/augment.hpp) so that unseen places are covered better.
struct SpeedSetsConfig {
  std::string family = "fixed";   // fixed | hybrid (trajset::BinFamily's spellings)
  trajset::AugmentOptions augment;  // mirror, scales, rotations_deg (none by default)
  std::size_t min_gain = 1;         // fixed bins: stop at picks covering fewer new futures
  std::size_t refine = 0;           // fixed bins: refine_to_means iterations (0: none)
};

struct SetsConfig {
  std::vector<double> fixed_epsilons_m{2.0, 4.0, 8.0};
  std::vector<int> fixed_sizes;             // fixed_k<K>: MultiPath's fixed anchors
  std::vector<double> dynamic_epsilons_m{3.0};
  std::vector<int> dynamic_sizes;           // dynamic_k<K>: dynamic anchors
  double dynamic_sizes_epsilon_m = 2.0;     // the epsilon dynamic_k<K> is pruned at
  std::vector<double> hybrid_epsilons_m{4.0};
  // The joint hybrids (hybrid_eps<E>, hybrid speed bins, the curve) keep the greedy's
  // redundant picks (trajset::HybridSetOptions::drop_redundant off): the sets of runs
  // made before the reverse delete existed.
  bool hybrid_keep_redundant = false;
  std::vector<double> speed_epsilons_m;  // speed_eps<E> (none by default)
  SpeedSetsConfig speed;
  std::vector<double> curve_epsilons_m{1.0, 2.0, 3.0, 4.0, 5.0, 8.0};  // Fig. 5
  std::vector<double> coverage_epsilons_m{1.0, 2.0, 4.0};  // coverage of the val futures
  std::vector<double> picture_speeds_mps{2.0, 8.0, 15.0};  // Fig. 7 dynamic pictures
  std::string control_grid;  // "lat=MIN:MAX:STEP,lon=..." (trajset's default when empty)
  std::vector<SetFileEntry> files;  // sets read from files, next to those built
};

// One model of the study.
struct ModelEntry {
  std::string name;  // a safe file stem (models/<name>/ holds its outputs)
  // A physics baseline (no training) or a learned model (needs the libtorch build).
  PredictorKind kind = PredictorKind::kConstantVelocityHeading;
  std::string set;    // covernet: its trajectory set; multipath: its anchors
  int num_modes = 0;  // mtp: number of regressed modes
  std::string label;  // name shown in tables and figures (default: name)
  // Learned models: the experiment's training defaults with this entry's "training" and
  // "model" overrides laid over them, typed and validated when the config loads. The
  // model's kind and modes come from the entry; its trajectory_set is the set's file
  // relative to RUN_DIR (sets/<set>.npy | .json), and data the study's, until the train
  // stage makes them absolute (Experiment::train_config).
  config::TrainConfig training;
  // Learned models: one training run per seed (training.seeds), each evaluated, the table
  // showing their mean and spread; empty: one run with training.seed.
  std::vector<std::uint64_t> seeds;
  // Fine-tuning (docs/experiment.md "Pretraining and fine-tuning"): the entry whose
  // trained best.pt this one starts from ("" : random weights). training.init holds how
  // (load, freeze, head) and, until the train stage makes it absolute, the checkpoint
  // relative to RUN_DIR (init_checkpoint_of).
  std::string init_from;
  // The entry's own training data (its train and selection splits): a built-in world of
  // its own, generated once into RUN_DIR/data/models/<name>/world. Evaluation stays the
  // study's val split. nullopt: the study's data.
  std::optional<DataConfig> data;

  bool learned() const { return config::learned_kind(kind).has_value(); }
  std::string display_name() const { return label.empty() ? name : label; }
};

struct EvaluationConfig {
  std::size_t max_samples = 0;  // of the val split, evenly spaced; 0: all
  int hit_k_max = 15;           // Fig. 6: HitRate_{k, d} for k = 1 .. hit_k_max
  double hit_distance_m = 2.0;
  int top_modes = 25;           // modes kept per prediction (the challenge's limit)
  bool off_road = true;         // OffRoadRate (needs the map expansion)
  // Every model's modes conditioned on the drivable area before the top_modes are kept
  // (eval/on_road_first.hpp: off-road modes get probability 0). Beyond the paper; needs
  // off_road. Off by default: the paper's protocol.
  bool on_road_first = false;
  int examples = 3;             // Fig. 4: example agents (rows)
  std::vector<std::string> example_models;  // Fig. 4 columns (default: up to 4 models)
};

struct ExperimentConfig {
  std::string name = "experiment";
  DataConfig data;
  SetsConfig sets;
  // The "training" section: defaults of every learned model (its "model" part without kind,
  // set or modes), as config::TrainConfig.
  config::TrainConfig training;
  std::vector<std::uint64_t> training_seeds;  // the training section's "seeds" (empty: none)
  std::vector<ModelEntry> models;
  EvaluationConfig evaluation;
  std::string source;  // the file it was read from (messages)

  const ModelEntry* find_model(const std::string& name) const;
};

// A set the sets stage builds.
struct SetSpec {
  std::string name;  // fixed_eps4, fixed_k16, dynamic_eps3, dynamic_k16, hybrid_eps4
  SetKind kind = SetKind::kFixed;
  double epsilon_m = 0.0;   // 0 for the _k sets of fixed kind (found by bisection)
  int max_size = 0;         // _k sets: at most this many elements
  std::filesystem::path source;  // a set read from this file (SetsConfig::files); empty: built
  bool speed_conditioned = false;  // speed_eps<E>: kind kDynamic (a set JSON), SetsConfig::speed
  std::string file() const; // relative to RUN_DIR: sets/<name>.npy | .json
};
std::vector<SetSpec> set_specs(const SetsConfig& sets);

// The best.pt of `source`'s run with `seed` (nullopt: its single run), relative to RUN_DIR:
// models/<source>[/seed<S>]/train/best.pt.
std::string init_checkpoint_of(const std::string& source, std::optional<std::uint64_t> seed);
// The run of `source` that the run `seed` of an entry fine-tunes from: the same seed when
// `source` trains per seed, else its single run (nullopt).
std::optional<std::uint64_t> init_source_run(const ModelEntry& source, std::optional<std::uint64_t> seed,
                                             std::uint64_t single_seed);

// "%g" of a distance, the spelling inside set names.
std::string format_number(double value);

// Strict parse (see the top of this file). `where` names the file in messages.
ExperimentConfig parse_experiment_config(const nlohmann::json& j, const std::string& where);
ExperimentConfig load_experiment_config(const std::filesystem::path& path);

// The parts of a config, as canonical JSON: what each stage's hash is computed from.
nlohmann::json to_json(const DataConfig& data);
nlohmann::json to_json(const ModelEntry& model);
nlohmann::json to_json(const EvaluationConfig& evaluation);
nlohmann::json to_json(const SpeedSetsConfig& speed);
nlohmann::json to_json(const SetsConfig& sets);
// The whole config, canonical (RUN_DIR/config.json).
nlohmann::json to_json(const ExperimentConfig& config);

}  // namespace covernet::experiment
