// `covernet synth`: writes a deterministic synthetic world as a nuScenes dataroot.

#include <nlohmann/json.hpp>

#include "covernet/cli/commands.hpp"
#include "covernet/cli/output.hpp"
#include "covernet/core/error.hpp"
#include "covernet/synth/dataroot.hpp"

namespace covernet::cli {

namespace {

struct SynthArgs {
  std::string out, version = "v1.0-synth", png, overview_dir;
  int scenes = 10, maps = 4, vehicles = 26, pedestrians = 14;
  std::uint64_t seed = 0;
  double seconds = 20.0, val_fraction = 0.2;
  bool no_masks = false, quiet = false;
};

int run_synth(const SynthArgs& a) {
  if (!a.png.empty()) {
    check_pictures_available("--png");
    check_output_path(a.png, "--png");
  }
  synth::SynthOptions o;
  o.out = a.out;
  o.version = a.version;
  o.scenes = a.scenes;
  o.seed = a.seed;
  o.maps = a.maps;
  o.val_fraction = a.val_fraction;
  o.traffic.scene_seconds = a.seconds;
  o.traffic.vehicles = a.vehicles;
  o.traffic.pedestrians = a.pedestrians;
  o.write_map_masks = !a.no_masks;
  o.overview_png = a.png;
  o.overview_dir = a.overview_dir;
  o.show_progress = !a.quiet;
  if (const std::string problem = o.validate(); !problem.empty()) throw InputError("synth: " + problem);
  const synth::SynthSummary s = synth::generate_dataroot(o);
  nlohmann::ordered_json summary = {
      {"out", a.out},
      {"version", a.version},
      {"seed", a.seed},
      {"scenes", s.scenes},
      {"maps", s.maps},
      {"samples", s.samples},
      {"annotations", s.annotations},
      {"instances", s.instances},
      {"prediction_samples", s.prediction_samples},
      {"split", {{"train", {{"scenes", s.train_scenes}, {"samples", s.train_samples}}},
                 {"val", {{"scenes", s.val_scenes}, {"samples", s.val_samples}}}}},
      {"split_file", (std::filesystem::path(a.out) / "maps" / "prediction" / "splits.json").string()},
      {"seconds", s.seconds}};
  if (!s.overviews.empty()) {
    std::vector<std::string> files;
    for (const auto& p : s.overviews) files.push_back(p.string());
    summary["overviews"] = files;
  }
  print_summary(summary);
  return 0;
}

}  // namespace

void add_synth_commands(CLI::App& app, Action& action) {
  auto args = std::make_shared<SynthArgs>();
  CLI::App* cmd = app.add_subcommand(
      "synth", "Write a deterministic synthetic driving world as a nuScenes dataroot (tables, "
               "map expansion, prediction split with train/val in maps/prediction/splits.json)");
  cmd->add_option("--out", args->out, "dataroot folder to write (created)")->required();
  cmd->add_option("--scenes", args->scenes, "number of scenes")->capture_default_str();
  cmd->add_option("--seed", args->seed, "seed: same seed, byte-identical output")->capture_default_str();
  cmd->add_option("--version", args->version, "table folder name")->capture_default_str();
  cmd->add_option("--maps", args->maps, "number of maps (scene i uses map i % maps)")->capture_default_str();
  cmd->add_option("--seconds", args->seconds, "seconds per scene (2 Hz samples)")->capture_default_str();
  cmd->add_option("--vehicles", args->vehicles, "driving vehicles per scene, ego included")->capture_default_str();
  cmd->add_option("--pedestrians", args->pedestrians, "pedestrians per scene")->capture_default_str();
  cmd->add_option("--val-fraction", args->val_fraction, "fraction of scenes in the val split")->capture_default_str();
  cmd->add_option("--png", args->png, "write a PNG overview of the first scene (map and tracks)");
  cmd->add_option("--overview-dir", args->overview_dir, "write a PNG overview of every scene into this folder");
  cmd->add_flag("--no-masks", args->no_masks, "do not write the drivable-area mask PNGs of map.json");
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  cmd->callback([args, &action] { action = [args] { return run_synth(*args); }; });
}

}  // namespace covernet::cli
