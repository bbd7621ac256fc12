#include "covernet/train/loader.hpp"

#include <chrono>
#include <cmath>
#include <numeric>

#include "covernet/core/error.hpp"
#include "covernet/core/even_spread.hpp"
#include "covernet/core/random.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"

namespace covernet::train {

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Stream of covernet::derive_seed for the epoch shuffle ("shuf").
constexpr std::uint64_t kShuffleDomain = 0x73687566;

}  // namespace

std::array<float, kStateSize> model_state(const data::AgentSample& sample) {
  return model_state(data::model_input_kinematics(sample));
}

std::array<float, kStateSize> model_state(const data::ModelKinematics& k) {
  return {k.speed_mps, k.acceleration_mps2, k.heading_change_rate_radps,
          k.speed_valid, k.acceleration_valid, k.heading_change_rate_valid};
}

void rgb_to_chw(std::span<const std::uint8_t> rgb, int rows, int cols, float* chw) {
  const std::size_t plane = static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  for (std::size_t p = 0; p < plane; ++p) {
    for (std::size_t c = 0; c < 3; ++c) chw[c * plane + p] = static_cast<float>(rgb[p * 3 + c]) / 255.0f;
  }
}

std::string LoaderOptions::validate() const {
  if (rows < 1 || cols < 1) {
    return "raster size " + std::to_string(rows) + "x" + std::to_string(cols) + ": must be at least 1x1";
  }
  if (horizon_points < 1) return "horizon_points = " + std::to_string(horizon_points) + ": must be >= 1";
  if (threads < 1) return "loader threads = " + std::to_string(threads) + ": must be >= 1";
  if (prefetch_batches < 1) return "prefetch_batches = " + std::to_string(prefetch_batches) + ": must be >= 1";
  const LoaderAugmentation& a = augmentation;
  if (std::string problem = a.options.validate(); !problem.empty()) return problem;
  if (a.options.transforms()) {
    if (std::string problem = a.raster.validate(); !problem.empty()) return "augmentation: " + problem;
    if (a.raster.rows != rows || a.raster.cols != cols) {
      return "augmentation: raster geometry " + std::to_string(a.raster.rows) + "x" + std::to_string(a.raster.cols) +
             ": must be the loader's raster size " + std::to_string(rows) + "x" + std::to_string(cols);
    }
  }
  if (a.options.history_dropout > 0.0 && !a.render_without_history) {
    return "augmentation.history_dropout > 0 needs a raster source without history (render_without_history)";
  }
  return "";
}

BatchLoader::BatchLoader(const std::vector<data::AgentSample>& samples, RenderFn render,
                         std::vector<std::vector<std::size_t>> jobs, LoaderOptions options)
    : samples_(samples), render_(std::move(render)), jobs_(std::move(jobs)), options_(options) {
  if (const std::string problem = options_.validate(); !problem.empty()) {
    throw std::invalid_argument("BatchLoader: " + problem);
  }
  for (const auto& job : jobs_) {
    for (std::size_t i : job) {
      if (i >= samples_.size()) {
        throw std::invalid_argument("BatchLoader: sample index " + std::to_string(i) + " >= " +
                                    std::to_string(samples_.size()) + " samples");
      }
    }
  }
  const int threads = std::min<int>(options_.threads, std::max<std::size_t>(jobs_.size(), 1));
  workers_.reserve(threads);
  for (int t = 0; t < threads; ++t) workers_.emplace_back([this] { work(); });
}

BatchLoader::~BatchLoader() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  space_.notify_all();
  ready_.notify_all();
  for (auto& w : workers_) w.join();
}

Batch BatchLoader::build(std::size_t job) const {
  const int rows = options_.rows, cols = options_.cols, horizon = options_.horizon_points;
  const std::size_t image_floats = 3 * static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols);
  Batch b;
  b.index = job;
  b.samples = jobs_[job];
  const std::size_t n = b.samples.size();
  b.images.resize(n * image_floats);
  b.state.resize(n * kStateSize);
  b.future.resize(n * static_cast<std::size_t>(horizon) * 2);
  std::vector<std::uint8_t> rgb(static_cast<std::size_t>(rows) * cols * 3), warped;
  const LoaderAugmentation& augment = options_.augmentation;
  const bool augmenting = augment.options.any();
  if (augment.options.transforms()) warped.resize(rgb.size());
  for (std::size_t j = 0; j < n; ++j) {
    const data::AgentSample& s = samples_[b.samples[j]];
    const SampleAugmentation draw =
        augmenting ? draw_augmentation(augment.options, augment.seed, augment.epoch, b.samples[j]) : SampleAugmentation{};
    if (s.future_agent.size() < static_cast<std::size_t>(horizon)) {
      throw InputError(located(s.token(), "future has " + std::to_string(s.future_agent.size()) +
                                              " points, the model needs " + std::to_string(horizon)));
    }
    for (int t = 0; t < horizon; ++t) {
      const geometry::Vec2 given = s.future_agent[t];
      if (!std::isfinite(given.x) || !std::isfinite(given.y)) {
        throw InputError(located(s.token(), "future point " + std::to_string(t) + " is not finite"));
      }
      // The future moves with the raster (augmentation.hpp): the same map pixels.
      const geometry::Vec2 p = draw.moves() ? draw.apply(given) : given;
      b.future[(j * horizon + t) * 2] = static_cast<float>(p.x);
      b.future[(j * horizon + t) * 2 + 1] = static_cast<float>(p.y);
    }
    const data::ModelKinematics kinematics = data::model_input_kinematics(s);
    const auto state = model_state(draw.drop_state ? without_dynamics(kinematics) : kinematics);
    std::copy(state.begin(), state.end(), b.state.begin() + j * kStateSize);
    std::fill(rgb.begin(), rgb.end(), 0);
    (draw.drop_history ? augment.render_without_history : render_)(s, rgb);
    if (draw.moves()) {
      warp_raster(rgb, warped, augment.raster, draw);
      rgb_to_chw(warped, rows, cols, b.images.data() + j * image_floats);
    } else {
      rgb_to_chw(rgb, rows, cols, b.images.data() + j * image_floats);
    }
  }
  return b;
}

void BatchLoader::work() {
  for (;;) {
    std::size_t job;
    {
      std::unique_lock lock(mutex_);
      // Bounded: start job j only once j < next_out_ + prefetch_batches.
      space_.wait(lock, [&] {
        return stop_ || error_ || next_job_ >= jobs_.size() ||
               next_job_ < next_out_ + static_cast<std::size_t>(options_.prefetch_batches);
      });
      if (stop_ || error_ || next_job_ >= jobs_.size()) return;
      job = next_job_++;
    }
    const auto t0 = Clock::now();
    try {
      Batch b = build(job);
      const double dt = seconds_since(t0);
      {
        std::lock_guard lock(mutex_);
        stats_.produce_s += dt;
        done_.emplace(job, std::move(b));
      }
    } catch (...) {
      std::lock_guard lock(mutex_);
      if (!error_) error_ = std::current_exception();
    }
    ready_.notify_all();
  }
}

std::optional<Batch> BatchLoader::next() {
  const auto t0 = Clock::now();
  std::unique_lock lock(mutex_);
  if (next_out_ >= jobs_.size()) return std::nullopt;
  ready_.wait(lock, [&] { return error_ || done_.count(next_out_) > 0; });
  if (error_) std::rethrow_exception(error_);
  auto node = done_.extract(next_out_);
  ++next_out_;
  stats_.wait_s += seconds_since(t0);
  stats_.batches += 1;
  stats_.samples += node.mapped().samples.size();
  lock.unlock();
  space_.notify_all();
  return std::move(node.mapped());
}

LoaderStats BatchLoader::stats() const {
  std::lock_guard lock(mutex_);
  return stats_;
}

std::vector<std::size_t> epoch_order(std::size_t n, std::uint64_t seed, int epoch) {
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  Random random(derive_seed(seed, kShuffleDomain, static_cast<std::uint64_t>(epoch)));
  for (std::size_t i = n; i > 1; --i) {
    const auto j = static_cast<std::size_t>(random.integer(0, static_cast<int>(i - 1)));
    std::swap(order[i - 1], order[j]);
  }
  return order;
}

std::vector<std::vector<std::size_t>> epoch_batches(std::size_t n, int batch_size, std::uint64_t seed,
                                                    int epoch, const EpochBatchOptions& options) {
  const auto [shuffle, drop_last, rank, world_size] = options;
  if (batch_size < 1 || world_size < 1 || rank < 0 || rank >= world_size || batch_size % world_size != 0) {
    throw std::invalid_argument("epoch_batches: batch " + std::to_string(batch_size) + ", rank " +
                                std::to_string(rank) + " of " + std::to_string(world_size) +
                                ": the batch must be a positive multiple of the world size");
  }
  std::vector<std::size_t> order;
  if (shuffle) {
    order = epoch_order(n, seed, epoch);
  } else {
    order.resize(n);
    std::iota(order.begin(), order.end(), std::size_t{0});
  }
  const std::size_t b = static_cast<std::size_t>(batch_size);
  std::vector<std::vector<std::size_t>> batches;
  for (std::size_t start = 0; start < n; start += b) {
    const std::size_t size = std::min(b, n - start);
    if (size < b && drop_last) break;
    // Equal consecutive slices; a partial last batch (drop_last false) splits as evenly as
    // it can, the first ranks taking one more.
    const std::size_t w = static_cast<std::size_t>(world_size), r = static_cast<std::size_t>(rank);
    const std::size_t base = size / w, extra = size % w;
    const std::size_t lo = r * base + std::min(r, extra), hi = lo + base + (r < extra ? 1 : 0);
    batches.emplace_back(order.begin() + start + lo, order.begin() + start + hi);
  }
  return batches;
}

}  // namespace covernet::train
