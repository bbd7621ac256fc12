// train() and load_predictor() for real data: nuScenes tables (or a synthetic dataroot),
// the prediction split's agent samples, raster::Rasterizer, model::make_model.

#include <iostream>

#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/data/nuscenes/split_samples.hpp"
#include "covernet/raster/rasterizer.hpp"
#include "covernet/train/device.hpp"
#include "covernet/train/trainer.hpp"

namespace covernet::train {

namespace {

// The split roles against the dataroot's scene lists, before any work: the fitted and
// the selection split must not share scenes (config/splits.hpp).
void check_split_roles(const TrainConfig& config) {
  if (config.selection_split().empty()) return;
  const config::SplitProblem p =
      config::split_roles_problem(config.split_roles(), config::dataroot_scene_resolver(config.dataroot, config.splits));
  if (!p.empty()) throw InputError("config: data." + p.field + ": " + p.what + " (in " + config.dataroot.string() + ")");
}

RenderFn rasterizer_render(const raster::Rasterizer& rasterizer) {
  return [&rasterizer](const data::AgentSample& sample, std::span<std::uint8_t> rgb) {
    rasterizer.render_into(sample.token(), rgb);
  };
}

}  // namespace

TrainResult train(const TrainConfig& config, const std::filesystem::path& run_dir, const RunOptions& options) {
  if (std::string problem = config.validate(); !problem.empty()) throw InputError("config: " + problem);
  if (config.dataroot.empty()) throw InputError("config: data.dataroot is empty");
  const DistributedEnv& env = options.distributed;
  data::nuscenes::LoadOptions load_options;
  load_options.show_progress = env.is_main() && options.show_progress;
  check_split_roles(config);
  const auto tables = data::nuscenes::Tables::load(config.dataroot, config.version, load_options);
  const int horizon = config.model.horizon_points;
  TrainInputs inputs;
  {
    SplitSamples train_split =
        load_split_samples(tables, config.train_split, horizon, config.max_train_samples, config.splits);
    inputs.train_samples = std::move(train_split.samples);
    if (env.is_main()) {
      std::cerr << "covernet train: " << inputs.train_samples.size() << " training samples of split '"
                << config.train_split << "' (" << train_split.short_future << " of " << train_split.tokens
                << " tokens left out: future shorter than " << horizon << " points)\n";
    }
  }
  // Validation (best.pt) on the selection split; an evaluation split (val_split next to
  // a select_split) is never loaded here.
  if (const std::string& selection = config.selection_split(); !selection.empty()) {
    SplitSamples val_split = load_split_samples(tables, selection, horizon, config.max_val_samples, config.splits);
    inputs.val_samples = std::move(val_split.samples);
    if (env.is_main()) {
      std::cerr << "covernet train: " << inputs.val_samples.size() << " validation samples of split '" << selection
                << "' (best.pt is selected on it)\n";
    }
  }
  const raster::Rasterizer rasterizer(tables, config.raster);
  inputs.render = rasterizer_render(rasterizer);
  // History dropout draws some training rasters without history, from the same rasterizer
  // (and its map cache).
  if (config.augmentation.history_dropout > 0.0) {
    inputs.render_without_history = [&rasterizer](const data::AgentSample& sample, std::span<std::uint8_t> rgb) {
      rasterizer.render_into(sample.token(), rgb, 0.0);
    };
  }
  inputs.rows = config.raster.rows();
  inputs.cols = config.raster.cols();
  return train_on(config, inputs, run_dir, options);
}

std::unique_ptr<predict::Predictor> load_predictor(const std::filesystem::path& checkpoint,
                                                   const data::nuscenes::Tables& tables, int top,
                                                   const std::string& device) {
  if (top < 1) throw InputError("top = " + std::to_string(top) + ": must be >= 1 (modes kept per prediction)");
  const torch::Device on = resolve_device(device, "--device");
  LoadedModel loaded = load_checkpoint_model(checkpoint);
  loaded.model->to(on);
  if (loaded.config.channels_last) to_channels_last(*loaded.model);
  auto rasterizer = std::make_shared<raster::Rasterizer>(tables, loaded.config.raster);
  RenderFn render = rasterizer_render(*rasterizer);
  return make_learned_predictor(loaded.model, std::move(render), loaded.config.raster.rows(),
                                loaded.config.raster.cols(), top, std::string(config::name(loaded.config.model.kind)),
                                rasterizer);
}

}  // namespace covernet::train
