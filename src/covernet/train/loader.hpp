#pragma once
// The training data path, free of libtorch: agent samples of a split, the model's state
// vector, the per-epoch shuffle, and a loader whose worker threads render rasters on the
// fly and assemble whole batches ahead of the training step (a bounded queue).
//
// The raster source is a value (RenderFn) so that tests feed small synthetic images; the
// trainer uses raster::Rasterizer::render_into for real data. The training loader also
// augments its samples (LoaderAugmentation, train/augmentation.hpp); off by default.

#include <array>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <span>
#include <string>
#include <thread>
#include <vector>

#include "covernet/config/augmentation_config.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/data/nuscenes/split_samples.hpp"
#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/train/augmentation.hpp"

namespace covernet::train {

// Draws the input raster of `sample` into `rgb`: rows * cols * 3 bytes, row-major, RGB
// (raster::Image layout). Called from several loader threads at once: must be thread-safe.
using RenderFn = std::function<void(const data::AgentSample& sample, std::span<std::uint8_t> rgb)>;

// The model's state input per sample: data::model_input_kinematics in its field order
// (speed m/s, acceleration m/s^2, heading change rate rad/s, then the three validity
// flags). Never NaN: unknown quantities are 0 with flag 0.
inline constexpr int kStateSize = 6;
std::array<float, kStateSize> model_state(const data::AgentSample& sample);
std::array<float, kStateSize> model_state(const data::ModelKinematics& kinematics);

// 8-bit HWC RGB -> float32 CHW in [0, 1] (x / 255), the model's image layout.
void rgb_to_chw(std::span<const std::uint8_t> rgb, int rows, int cols, float* chw);

// One batch, ready to become tensors. Shapes: images [size, 3, rows, cols] in [0, 1];
// state [size, kStateSize]; future [size, T, 2], agent frame, metres.
struct Batch {
  std::size_t index = 0;             // position in the loader's job list
  std::vector<std::size_t> samples;  // indices into the sample list
  std::vector<float> images, state, future;
  int size() const { return static_cast<int>(samples.size()); }
};

// Per-sample augmentation (train/augmentation.hpp): set on the fitted split's loader
// only. Sample i of epoch e draws draw_augmentation(options, seed, e, i): the batches do
// not depend on the thread count, as without augmentation.
struct LoaderAugmentation {
  config::AugmentationConfig options;  // all off by default
  std::uint64_t seed = 0;
  int epoch = 0;
  RasterGeometry raster;  // where render draws the agent; its size the loader's (when transforms())
  RenderFn render_without_history;  // the raster with history_s = 0 (when history_dropout > 0)
};

struct LoaderOptions {
  int rows = 0, cols = 0;    // raster size, pixels
  int horizon_points = 12;   // T of every future
  int threads = 2;           // worker threads, >= 1
  int prefetch_batches = 4;  // most batches built ahead of the consumer, >= 1
  LoaderAugmentation augmentation;
  std::string validate() const;
};

// What the loader measured. wait_s is how long next() blocked for a batch not yet built:
// near zero when the loader keeps ahead of the step.
struct LoaderStats {
  std::uint64_t batches = 0, samples = 0;
  double wait_s = 0.0;     // consumer time blocked in next()
  double produce_s = 0.0;  // worker time building batches, summed over workers
};

// Builds jobs[0], jobs[1], ... (each a list of sample indices) on worker threads, at most
// prefetch_batches ahead of the consumer, and hands them out in job order, so the batch
// sequence does not depend on the thread count. A worker's exception (an unreadable map,
// a bad future) is rethrown by next().
class BatchLoader {
 public:
  BatchLoader(const std::vector<data::AgentSample>& samples, RenderFn render,
              std::vector<std::vector<std::size_t>> jobs, LoaderOptions options);
  ~BatchLoader();
  BatchLoader(const BatchLoader&) = delete;
  BatchLoader& operator=(const BatchLoader&) = delete;

  // The next batch in job order; nullopt after the last.
  std::optional<Batch> next();
  LoaderStats stats() const;

 private:
  void work();
  Batch build(std::size_t job) const;

  const std::vector<data::AgentSample>& samples_;
  RenderFn render_;
  std::vector<std::vector<std::size_t>> jobs_;
  LoaderOptions options_;

  mutable std::mutex mutex_;
  std::condition_variable ready_, space_;
  std::map<std::size_t, Batch> done_;  // built, not yet taken
  std::size_t next_job_ = 0;           // next job a worker takes
  std::size_t next_out_ = 0;           // next job next() returns
  bool stop_ = false;
  std::exception_ptr error_;
  LoaderStats stats_;
  std::vector<std::thread> workers_;
};

// The sample order of one epoch: a permutation of [0, n) by Fisher-Yates with
// covernet::Random seeded from (seed, epoch), so it is the same on every platform and
// recomputed, not stored, on resume.
std::vector<std::size_t> epoch_order(std::size_t n, std::uint64_t seed, int epoch);

struct EpochBatchOptions {
  bool shuffle = true;    // false: the order is 0..n-1
  bool drop_last = true;  // drop the last partial global batch
  int rank = 0, world_size = 1;
};

// The batches of one epoch for one rank: the epoch's order cut into global batches of
// `batch_size`, each split into `world_size` equal consecutive slices of which rank `rank`
// keeps its own. batch_size must be a multiple of world_size.
std::vector<std::vector<std::size_t>> epoch_batches(std::size_t n, int batch_size, std::uint64_t seed,
                                                    int epoch, const EpochBatchOptions& options = {});

// The samples training reads: data/nuscenes/split_samples.hpp.
using data::nuscenes::load_split_samples;
using data::nuscenes::SplitSamples;

}  // namespace covernet::train
