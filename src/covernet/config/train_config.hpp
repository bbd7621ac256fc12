#pragma once
// The training config (`covernet train --config`, and each learned model of an
// experiment): one JSON object, docs/training.md. Torch-free: it loads and validates in
// any build, so that a typo fails at once, not when a training stage starts.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "covernet/config/augmentation_config.hpp"
#include "covernet/config/init_config.hpp"
#include "covernet/config/json_reader.hpp"
#include "covernet/config/kinds.hpp"
#include "covernet/config/model_config.hpp"
#include "covernet/config/splits.hpp"
#include "covernet/raster/raster_options.hpp"

namespace covernet::config {

struct TrainConfig {
  ModelConfig model;
  // data
  std::filesystem::path dataroot;
  std::string version = "v1.0-trainval";
  // train_split: fitted on. select_split: picks best.pt (the lowest minADE_5 of an
  // epoch); when empty, val_split does, as it always did. val_split with a select_split:
  // the evaluation split it is kept apart from (config/splits.hpp), which training never
  // looks at; "" for none.
  std::string train_split = "train", val_split = "val", select_split;
  bool allow_selection_on_eval_split = false;
  DerivedSplits splits;  // "splits": splits defined from the dataroot's (config/splits.hpp)
  // max_val_samples caps the selection split's samples (the split validated each epoch).
  std::size_t max_train_samples = 0, max_val_samples = 0;  // 0: all
  raster::RasterOptions raster;
  // optimisation
  Optimizer optimizer = Optimizer::kSgd;
  double lr = 1e-4, momentum = 0.9, weight_decay = 5e-4;
  std::vector<int> lr_drop_epochs;  // lr *= lr_drop_factor at each
  double lr_drop_factor = 0.1;
  int batch_size = 64, epochs = 20;
  std::uint64_t seed = 0;
  int threads = 0, loader_threads = 0;  // 0: all cores
  int checkpoint_every_steps = 0;       // 0: only at epoch end
  // Where and how fast (docs/training.md "Devices and speed"). device: auto (CUDA when
  // this libtorch has it and a GPU is there, else the CPU), cpu, cuda, cuda:N.
  std::string device = "auto";
  MixedPrecision mixed_precision = MixedPrecision::kNone;
  // Each step's batch in this many equal micro-batches, gradients summed before the
  // optimiser step: the same step as one batch (up to float rounding; BatchNorm sees
  // micro-batch statistics), in 1/N of the activation memory.
  int accumulation_steps = 1;
  bool channels_last = false;    // images and conv weights in NHWC
  bool cudnn_benchmark = false;  // cuDNN picks its fastest algorithms (CUDA only)
  // Memory (docs/training.md "Memory"): before the first step the trainer estimates one
  // step's memory on its device and, when it exceeds memory_limit_gb (0: what the device
  // has available then), splits each batch into more micro-batches (fit_memory
  // micro_batches), refuses (refuse), or does not check (off).
  double memory_limit_gb = 0.0;
  MemoryFit fit_memory = MemoryFit::kMicroBatches;
  // Fine-tuning (docs/training.md "Fine-tuning (init)"): a fresh run starts from another
  // run's checkpoint (all of it or its backbone), optionally with frozen layers. A resumed
  // run continues from its own checkpoint and never re-applies it. Absent: random weights.
  InitConfig init;
  // Training-time augmentation of the fitted split only (docs/training.md "Augmentation",
  // train/augmentation.hpp): all off by default.
  AugmentationConfig augmentation;

  // The rules of the optimisation and schedule fields: "<field> = <value>: <rule>", empty
  // when valid (the field spelt as in the file: "optimizer.lr").
  std::string validate_optimisation() const;
  // Everything: validate_optimisation(), the model's and the raster's rules, and the
  // model's input size equal to the raster's.
  std::string validate() const;

  // The split best.pt is picked on: select_split, else val_split ("" : none, best.pt is
  // the lowest train loss).
  const std::string& selection_split() const { return select_split.empty() ? val_split : select_split; }
  // The split roles (config/splits.hpp) as the data block gives them.
  SplitRoles split_roles() const;
};

// The fields of `reader`'s object laid over `config`: absent keys keep its values, so a
// partial object (an experiment's training defaults, a model's overrides) overlays a
// base. Strict (json_reader.hpp); does not validate.
void read_train_fields(ObjectReader& reader, TrainConfig& config);

// The spellings `device` takes: auto, cpu, cuda, cuda:N (N < 1000).
bool valid_device_name(std::string_view device);

// A whole training config: "model" required, defaults for the rest, validate().
TrainConfig parse_train_config(const nlohmann::json& j, const std::string& where);
TrainConfig load_train_config(const std::filesystem::path& path);
// Every field (the inverse of parse_train_config; checkpoints store it).
nlohmann::json to_json(const TrainConfig& config);

// The lr of epoch `epoch` (0-based): lr times lr_drop_factor for every entry of
// lr_drop_epochs <= epoch (a drop at E applies from the (E+1)-th epoch on, after E epochs).
double learning_rate(const TrainConfig& config, int epoch);

}  // namespace covernet::config
