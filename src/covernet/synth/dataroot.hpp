#pragma once
// The synthetic world written as a nuScenes dataroot, so that everything downstream reads
// it through the same loader as real data:
//   DIR/<version>/{category,attribute,visibility,instance,sensor,calibrated_sensor,
//                  ego_pose,log,scene,sample,sample_data,sample_annotation,map}.json
//   DIR/maps/<map token>.png                drivable-area masks (0.1 m/px, optional)
//   DIR/maps/expansion/<map name>.json      map expansion v1.3
//   DIR/maps/prediction/prediction_scenes.json   {scene name: ["<instance>_<sample>"]}
//   DIR/maps/prediction/splits.json         {"train": [scene names], "val": [...]}, and
//                                           "train_val" (held out of train for model
//                                           selection) when select_fraction > 0
// Same options (seed included) -> byte-identical files. See docs/synth.md.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "covernet/synth/road_map.hpp"
#include "covernet/synth/traffic.hpp"

namespace covernet::synth {

struct SynthOptions {
  std::filesystem::path out;           // the dataroot; created if missing
  std::string version = "v1.0-synth";  // the table folder's name
  int scenes = 10;
  std::uint64_t seed = 0;
  int maps = 4;                        // scene i drives on map i % maps
  double val_fraction = 0.2;           // every 1/val_fraction-th scene is "val"
  // Every 1/select_fraction-th of the other scenes is "train_val", the split a model is
  // selected on (0: none, and splits.json has train and val only, as before).
  double select_fraction = 0.0;
  MapOptions map;
  TrafficOptions traffic;
  bool write_map_masks = true;
  double mask_resolution_m_per_px = 0.1;  // the devkit's MapMask default
  std::filesystem::path overview_png;  // when set: an overview of scene 0
  std::filesystem::path overview_dir;  // when set: an overview of every scene, <name>.png
  bool show_progress = true;
  std::string validate() const;
};

struct SynthSummary {
  int scenes = 0, maps = 0;
  std::uint64_t samples = 0, annotations = 0, instances = 0;
  std::uint64_t prediction_samples = 0, train_samples = 0, val_samples = 0, select_samples = 0;
  int train_scenes = 0, val_scenes = 0, select_scenes = 0;
  double seconds = 0.0;
  std::vector<std::filesystem::path> overviews;
};

SynthSummary generate_dataroot(const SynthOptions& options);

// The prediction challenge's rule for one (vehicle track, sample): a vehicle, at least
// one past annotation, 6 s (12 samples) of future, moving at least 3.4 m from its
// present position within those 6 s, present position on the drivable area.
constexpr int kFutureSamples = 12;
constexpr double kMinMotion_m = 3.4;
bool prediction_eligible(const AgentTrack& track, int sample, const RoadMap& map);

// "synth-0000", ...: scene names; map names "synth-city-<i>".
std::string scene_name(int index);
std::string map_name(int index);
// Whether scene `index` is a validation scene.
bool is_val_scene(int index, int scenes, double val_fraction);
// The split of each of `scenes` scenes: val by is_val_scene; of the others (in order),
// train_val by is_val_scene over them with select_fraction; train the rest. Disjoint by
// construction.
enum class SceneSplit { kTrain, kSelect, kVal };
std::vector<SceneSplit> scene_splits(int scenes, double val_fraction, double select_fraction);

// Derived seeds of map i and scene i.
std::uint64_t map_seed(std::uint64_t seed, int index);
std::uint64_t scene_seed(std::uint64_t seed, int index);

}  // namespace covernet::synth
