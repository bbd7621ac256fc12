#pragma once
// What the learned models take besides the raster: the agent state vector and the
// trajectory set (CoverNet's classes, MultiPath's anchors), as tensors.
//
// State vector, [B, 6] float32, one row per agent (kStateDim columns):
//   0 speed m/s (>= 0), 1 longitudinal acceleration m/s^2, 2 yaw rate rad/s,
//   3 speed valid, 4 acceleration valid, 5 yaw rate valid (1 known, 0 unknown).
// No normalisation: the trunk concatenates the row, in these units, to the pooled image
// features and fc1 learns its scale (docs/models.md "The agent state input").
// NaN policy: the devkit gives NaN kinematics on an agent's first annotations (no
// previous one, or a gap > 1.5 s). data::model_input_kinematics turns each into value 0
// with flag 0, so a row is always finite; the flags let the network tell "unknown" from
// "zero". Nothing NaN reaches a model: state_tensor and check_state throw InputError for
// a non-finite value, a flag other than 0/1, a value that is not 0 while its flag is 0,
// or a negative speed, and every model's forward() runs check_state.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <span>
#include <string>
#include <unordered_map>

#include <torch/torch.h>

#include "covernet/data/agent_sample.hpp"
#include "covernet/trajset/dynamic_set.hpp"
#include "covernet/trajset/speed_conditioned_set.hpp"
#include "covernet/trajset/trajectory_set.hpp"

namespace covernet::model {

inline constexpr std::int64_t kStateDim = 6;

// The logit a model gives an agent's padding (ModelTrajectorySet below): softmax turns it
// into exactly 0 next to any real logit, and it stays finite in outputs and files.
inline constexpr float kPaddingLogit = -1e9f;

// [B, 6] float32 on the CPU, row b from kinematics[b] (layout above). Throws InputError
// ("state row b: ...") for a row the NaN policy forbids.
torch::Tensor state_tensor(std::span<const data::ModelKinematics> kinematics);

// Checks a state batch: [B, 6] float32 satisfying the NaN policy. `where` prefixes the
// InputError message.
void check_state(const torch::Tensor& state, const std::string& where);

// A trajectory set as a model uses it: fixed ([K, T, 2] once) or state-dependent —
// dynamic, hybrid or speed-conditioned — materialised per agent at its speed
// (trajset/dynamic_set.hpp, trajset/speed_conditioned_set.hpp). File by extension: .npy /
// .pkl fixed (trajset/set_io.hpp), .json dynamic, hybrid or speed-conditioned
// (trajset/set_file.hpp).
//
// K is the same for every agent; an agent whose speed bin holds fewer elements gets its
// bin's elements, then copies of its element 0 ("padding"). padding_mask says where they
// are, and the models give them no probability (a logit of kPaddingLogit). A copy can
// never be an agent's closest element either: it equals element 0, and the matching
// keeps the lowest index on ties (matching.hpp).
class ModelTrajectorySet {
 public:
  // `max_size` > 0 keeps the first max_size elements (a greedy cover's first picks;
  // profiles first for a dynamic set); it is an InputError when the set is smaller. The
  // horizon must be `horizon` points.
  static ModelTrajectorySet load(const std::filesystem::path& path, std::size_t horizon, std::size_t max_size);
  static ModelTrajectorySet fixed(trajset::TrajectorySet set);
  static ModelTrajectorySet dynamic(trajset::DynamicSet set, std::size_t max_size);
  // K = min(max_size, the largest bin) (max_size 0: the largest bin); each bin keeps its
  // first K elements.
  static ModelTrajectorySet speed_conditioned(trajset::SpeedConditionedSet set, std::size_t max_size);

  // The first n elements (n <= size()); shares the dynamic set.
  ModelTrajectorySet prefix(std::int64_t n) const;

  bool is_dynamic() const { return state_set_ != nullptr; }  // state-dependent
  std::int64_t size() const { return size_; }        // K
  std::int64_t horizon() const { return horizon_; }  // T
  // Fixed sets: [K, T, 2] float32 CPU. Dynamic sets: undefined tensor.
  const torch::Tensor& fixed_tensor() const { return fixed_; }

  // [B, K, T, 2] float32 on `device`, row b the set for agent b: the fixed set expanded
  // (no copy), or the dynamic set materialised at state[b, 0] (speed; 0 m/s where the
  // speed is unknown, by the NaN policy). Materialisations are cached by the speed's
  // float32 value (forward and loss of a batch ask for the same ones).
  torch::Tensor for_batch(const torch::Tensor& state, const torch::Device& device) const;

  // The dynamic set materialised at one speed, [K, T, 2] CPU (padded as above).
  torch::Tensor materialise(float speed_mps) const;

  // True when some agent can get padding: a speed bin holds fewer than K elements.
  bool can_pad() const { return can_pad_; }
  // [B, K] bool on `device`, true at each agent's padding; undefined when !can_pad().
  torch::Tensor padding_mask(const torch::Tensor& state, const torch::Device& device) const;

 private:
  torch::Tensor fixed_;
  std::shared_ptr<const trajset::SpeedConditionedSet> state_set_;  // a dynamic set is one bin
  std::int64_t size_ = 0, horizon_ = 0;
  bool can_pad_ = false;
  struct Cache {
    std::mutex mutex;
    std::unordered_map<std::uint32_t, torch::Tensor> by_speed_bits;
  };
  std::shared_ptr<Cache> cache_ = std::make_shared<Cache>();
};

}  // namespace covernet::model
