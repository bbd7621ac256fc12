#pragma once
// The three learned models behind TrajectoryModelImpl (trajectory_model.hpp). All share
// the trunk of the devkit's heads: backbone -> pooled features [B, F] ‖ state [B, 6] ->
// fc1 (F + 6 -> 4096) -> ReLU -> fc2. Modes are in the agent frame, metres. `raw` of
// every ModelOutput is the logits [B, M] (the pre-softmax scores); probabilities are
// softmax(logits) in training and inference alike.
//
// - CoverNet (paper §3): fc2 -> |K| logits, NO ReLU on them (the devkit's CoverNet applies
//   one, so its logits can never go negative: a known defect). modes = the set [B, K, T, 2]
//   (the fixed set expanded, or the dynamic/hybrid set materialised at each agent's
//   speed). Loss: cross-entropy to the element closest to the ground truth by
//   config.matching (mean | max | rms), for a dynamic set the closest element of that
//   agent's own materialised set.
//   With config.physics_element = constant_velocity_heading, the set gains one element
//   per agent, last (index K): the constant-velocity-and-heading trajectory at its speed
//   (physics_element.hpp); fc2 gives K + 1 logits, modes are [B, K + 1, T, 2], and the
//   cross-entropy target is the closest of all K + 1 (on an exact tie a set element,
//   being first, wins). The element is computed, not stored: no buffer for it.
// - MTP (Cui et al. 2019, as the devkit's MTP/MTPLoss): fc2 -> M*T*2 coordinates then M
//   logits; best mode by the devkit's angle rule (matching.hpp, threshold
//   config.mtp_angle_threshold_deg, random pick when none is within it); loss CE(best) +
//   alpha * smoothL1(best mode, gt).
// - MultiPath (Chai et al. 2019): K anchors (the first K of a fixed set, e.g. our greedy
//   cover's first picks, or of a dynamic set materialised at the agent's speed); fc2 ->
//   K*T*2 residuals then K logits; modes = anchors + residuals; best anchor = the anchor
//   (not the regressed mode) closest to the ground truth by config.matching (mean = the
//   average displacement); loss CE(best) + alpha * smoothL1(anchor + residual, gt) on the
//   best anchor only. The paper's Gaussian negative log-likelihood with unit variance is
//   L2; we use smooth L1 (beta 1) as MTP does, so alpha means the same in both.
//
// Speed-conditioned sets pad agents whose bin is smaller than K; both set models give
// the padding the logit kPaddingLogit, so its probability is 0 (model_inputs.hpp).
//
// Fixed sets and anchors are registered as the buffer "trajectory_set" [K, T, 2]: they
// move with the module to a device and are saved in (and checked against) checkpoints.

#include <memory>

#include <torch/torch.h>

#include "covernet/model/backbone.hpp"
#include "covernet/model/model_inputs.hpp"
#include "covernet/model/trajectory_model.hpp"

namespace covernet::model {

inline constexpr std::int64_t kHiddenUnits = 4096;  // the devkit's and paper's FC 4096

// The shared part: backbone + fc1 + ReLU, with the input checks every model runs.
class TrunkModelImpl : public TrajectoryModelImpl {
 public:
  TrunkModelImpl(const ModelConfig& config, std::int64_t fc2_outputs);
  const ModelConfig& config() const override { return config_; }
  BackboneImpl& backbone() { return *backbone_; }
  torch::nn::Linear& fc2() { return fc2_; }

 protected:
  // Checks images [B, 3, rows, cols] (finite) and state (check_state); returns fc2's
  // output [B, fc2_outputs].
  torch::Tensor head(const torch::Tensor& images, const torch::Tensor& state);

  ModelConfig config_;
  std::shared_ptr<BackboneImpl> backbone_;
  torch::nn::Linear fc1_{nullptr}, fc2_{nullptr};
};

// A set-based model's set: buffer for fixed sets, materialised for dynamic ones.
class SetModelImpl : public TrunkModelImpl {
 public:
  SetModelImpl(const ModelConfig& config, ModelTrajectorySet set, std::int64_t fc2_outputs_per_element);
  const ModelTrajectorySet& trajectory_set() const { return set_; }
  // [B, K, T, 2] on `device` for the batch's state.
  torch::Tensor elements(const torch::Tensor& state, const torch::Device& device);
  // `logits` [B, K + E] with every agent's padding (model_inputs.hpp) set to
  // kPaddingLogit; the E columns after the set's K (a CoverNet's physics element) are
  // never padding.
  torch::Tensor without_padding(const torch::Tensor& logits, const torch::Tensor& state) const;

 protected:
  // fc2 gives set.size() * fc2_outputs_per_element + extra_fc2_outputs values.
  SetModelImpl(const ModelConfig& config, ModelTrajectorySet set, std::int64_t fc2_outputs_per_element,
               std::int64_t extra_fc2_outputs);

  ModelTrajectorySet set_;
  torch::Tensor fixed_buffer_;  // [K, T, 2] for fixed sets
};

class CoverNetImpl : public SetModelImpl {
 public:
  CoverNetImpl(const ModelConfig& config, ModelTrajectorySet set);
  ModelOutput forward(const torch::Tensor& images, const torch::Tensor& state) override;
  torch::Tensor loss(const ModelOutput& output, const torch::Tensor& state, const torch::Tensor& future) override;
  // K, plus 1 with the physics element: the number of modes.
  std::int64_t num_modes() const { return set_.size() + (cv_times_.defined() ? 1 : 0); }

 private:
  torch::Tensor cv_times_;  // [T] the physics element's times (physics_element.hpp); undefined without one
};

class MtpImpl : public TrunkModelImpl {
 public:
  explicit MtpImpl(const ModelConfig& config);
  ModelOutput forward(const torch::Tensor& images, const torch::Tensor& state) override;
  torch::Tensor loss(const ModelOutput& output, const torch::Tensor& state, const torch::Tensor& future) override;
};

class MultiPathImpl : public SetModelImpl {
 public:
  MultiPathImpl(const ModelConfig& config, ModelTrajectorySet anchors);
  ModelOutput forward(const torch::Tensor& images, const torch::Tensor& state) override;
  torch::Tensor loss(const ModelOutput& output, const torch::Tensor& state, const torch::Tensor& future) override;
};

// make_model with the set given rather than read from config.trajectory_set (tests,
// callers holding a set in memory). `set` is ignored for MTP.
std::shared_ptr<TrajectoryModelImpl> make_model_with_set(const ModelConfig& config, ModelTrajectorySet set);

}  // namespace covernet::model
