#pragma once
// Which output a training target is matched to, and the losses built on it.
//
// - closest_elements: per sample, the set element (CoverNet class, MultiPath anchor)
//   nearest the ground truth by the trajectory distance of trajset/distance.hpp (mean =
//   ADE by default; max, rms for the paper's ablation), computed as that module computes
//   it (float32 point distances, double sums); ties go to the lowest index (the devkit's
//   argmin).
// - mtp_best_modes: the devkit's MTPLoss rule (nuscenes/prediction/models/mtp.py),
//   exactly: the angle between the LAST points of the ground truth and of each mode, seen
//   as vectors from the agent (degrees in [0, 180): 0 when either last point is the
//   origin, 180 - 1e-5 when a mode's last point is NaN); the modes with angle <=
//   threshold compete on mean point-wise L2 distance (ties to the lowest mode); when no
//   mode is within the threshold, a mode drawn uniformly at random. The draw uses
//   `generator` or, without one, libtorch's default CPU generator, so a run is
//   deterministic given torch::manual_seed (the devkit uses Python's `random`).
// - classification_regression_loss: CE(logits, best) + alpha * smooth L1 (beta 1) of the
//   best trajectory against the ground truth, each averaged over the batch (smooth L1
//   over the batch's B*T*2 coordinates), which equals the devkit's mean over samples of
//   (CE_b + alpha * mean_{T*2} smoothL1_b).

#include <optional>

#include <torch/torch.h>

#include "covernet/trajset/distance.hpp"

namespace covernet::model {

// candidates [B, K, T, 2] (or [K, T, 2], shared by the batch), future [B, T, 2] -> [B]
// int64 (CPU): index of the closest candidate per sample.
torch::Tensor closest_elements(const torch::Tensor& candidates, const torch::Tensor& future, trajset::Metric metric);

// The devkit's angle between two trajectories' last points, degrees. a, b: T x 2 floats
// (x0, y0, ...), same T.
double last_point_angle_deg(const float* ref, const float* other, std::size_t horizon);

// modes [B, M, T, 2], future [B, T, 2] -> [B] int64 (CPU): the best mode per sample.
torch::Tensor mtp_best_modes(const torch::Tensor& modes, const torch::Tensor& future, double threshold_deg,
                             std::optional<at::Generator> generator = std::nullopt);

// logits [B, K], trajectories [B, K, T, 2], best [B] int64, future [B, T, 2] -> scalar.
torch::Tensor classification_regression_loss(const torch::Tensor& logits, const torch::Tensor& trajectories,
                                             const torch::Tensor& best, const torch::Tensor& future,
                                             double regression_weight);

// Checks a ground-truth batch: [B, T, 2] float32, finite. InputError prefixed by `where`.
void check_future(const torch::Tensor& future, std::int64_t batch, std::int64_t horizon, const std::string& where);

}  // namespace covernet::model
