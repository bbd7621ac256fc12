#include "covernet/model/matching.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <sstream>
#include <utility>
#include <vector>

#include "covernet/core/error.hpp"

namespace covernet::model {

namespace {

std::string sizes_of(const torch::Tensor& t) {
  std::ostringstream os;
  os << t.sizes();
  return os.str();
}

torch::Tensor cpu_float(const torch::Tensor& t) {
  return t.detach().to(torch::kCPU, torch::kFloat32).contiguous();
}

}  // namespace

void check_future(const torch::Tensor& future, std::int64_t batch, std::int64_t horizon, const std::string& where) {
  if (future.dim() != 3 || future.size(0) != batch || future.size(1) != horizon || future.size(2) != 2) {
    throw InputError(located(where, "ground truth: expected [" + std::to_string(batch) + ", " + std::to_string(horizon) +
                                        ", 2], got " + sizes_of(future)));
  }
  if (future.scalar_type() != torch::kFloat32) throw InputError(located(where, "ground truth: expected float32"));
  if (!torch::isfinite(future).all().item<bool>()) {
    throw InputError(located(where, "ground truth holds NaN or infinite values"));
  }
}

torch::Tensor closest_elements(const torch::Tensor& candidates, const torch::Tensor& future, trajset::Metric metric) {
  const bool shared = candidates.dim() == 3;
  if ((candidates.dim() != 3 && candidates.dim() != 4) || future.dim() != 3) {
    throw std::invalid_argument("closest_elements: candidates " + sizes_of(candidates) + ", future " + sizes_of(future));
  }
  const std::int64_t batch = future.size(0), horizon = future.size(1);
  const std::int64_t k_count = candidates.size(shared ? 0 : 1);
  if (k_count == 0 || (!shared && candidates.size(0) != batch) || candidates.size(-2) != horizon ||
      candidates.size(-1) != 2 || future.size(2) != 2) {
    throw std::invalid_argument("closest_elements: candidates " + sizes_of(candidates) + ", future " + sizes_of(future));
  }
  const torch::Tensor c = cpu_float(candidates), f = cpu_float(future);
  const std::size_t stride = static_cast<std::size_t>(2 * horizon);
  torch::Tensor out = torch::empty({batch}, torch::kLong);
  auto* best_out = out.data_ptr<std::int64_t>();
  const float* cp = c.data_ptr<float>();
  const float* fp = f.data_ptr<float>();
  for (std::int64_t b = 0; b < batch; ++b) {
    const std::span<const float> truth(fp + b * stride, stride);
    const float* set = shared ? cp : cp + b * k_count * stride;
    double best = std::numeric_limits<double>::infinity();
    std::int64_t best_k = 0;
    for (std::int64_t k = 0; k < k_count; ++k) {
      const double d = trajset::trajectory_distance_bounded({set + k * stride, stride}, truth, metric, best);
      if (d < best) best = d, best_k = k;  // strict: ties keep the lowest index
    }
    best_out[b] = best_k;
  }
  return out;
}

double last_point_angle_deg(const float* ref, const float* other, std::size_t horizon) {
  constexpr double kEpsilon = 1e-5;  // the devkit's EPSILON
  const double rx = ref[2 * (horizon - 1)], ry = ref[2 * (horizon - 1) + 1];
  const double ox = other[2 * (horizon - 1)], oy = other[2 * (horizon - 1) + 1];
  if (std::isnan(ox) || std::isnan(oy) || std::isnan(rx) || std::isnan(ry)) return 180.0 - kEpsilon;
  const double norms = std::hypot(rx, ry) * std::hypot(ox, oy);
  // math.isclose(norms, 0) with its defaults holds only for exactly 0.
  if (norms == 0.0) return 0.0;
  const double cos_angle = std::clamp((rx * ox + ry * oy) / norms, -1.0, 1.0);
  const double angle = std::acos(cos_angle) * 180.0 / std::numbers::pi;
  return angle >= 180.0 ? angle - kEpsilon : angle;
}

torch::Tensor mtp_best_modes(const torch::Tensor& modes, const torch::Tensor& future, double threshold_deg,
                             std::optional<at::Generator> generator) {
  if (modes.dim() != 4 || future.dim() != 3 || modes.size(0) != future.size(0) || modes.size(2) != future.size(1) ||
      modes.size(3) != 2 || future.size(2) != 2 || modes.size(1) == 0 || future.size(1) == 0) {
    throw std::invalid_argument("mtp_best_modes: modes " + sizes_of(modes) + ", future " + sizes_of(future));
  }
  const std::int64_t batch = modes.size(0), m_count = modes.size(1), horizon = modes.size(2);
  const torch::Tensor m = cpu_float(modes), f = cpu_float(future);
  const std::size_t stride = static_cast<std::size_t>(2 * horizon);
  torch::Tensor out = torch::empty({batch}, torch::kLong);
  auto* best_out = out.data_ptr<std::int64_t>();
  for (std::int64_t b = 0; b < batch; ++b) {
    const float* truth = f.data_ptr<float>() + b * stride;
    const float* mb = m.data_ptr<float>() + b * m_count * stride;
    // Sorted by (angle, mode) as the devkit sorts its tuples; all with angle <= threshold.
    std::vector<std::pair<double, std::int64_t>> angles;
    for (std::int64_t k = 0; k < m_count; ++k) {
      angles.emplace_back(last_point_angle_deg(truth, mb + k * stride, static_cast<std::size_t>(horizon)), k);
    }
    std::sort(angles.begin(), angles.end());
    std::vector<std::pair<double, std::int64_t>> distances;
    for (const auto& [angle, k] : angles) {
      if (!(angle <= threshold_deg)) break;
      // The devkit's _compute_ave_l2_norms: mean over t of |gt_t - mode_t|.
      double sum = 0.0;
      for (std::int64_t t = 0; t < horizon; ++t) {
        const double dx = static_cast<double>(truth[2 * t]) - mb[k * stride + 2 * t];
        const double dy = static_cast<double>(truth[2 * t + 1]) - mb[k * stride + 2 * t + 1];
        sum += std::hypot(dx, dy);
      }
      distances.emplace_back(sum / static_cast<double>(horizon), k);
    }
    if (distances.empty()) {
      // Uniform over the M modes (the devkit's random.randint(0, num_modes - 1)).
      const c10::optional<at::Generator> gen = generator ? c10::optional<at::Generator>(*generator) : c10::nullopt;
      const torch::Tensor draw = at::randint(m_count, {1}, gen, torch::TensorOptions().dtype(torch::kLong));
      best_out[b] = draw.item<std::int64_t>();
    } else {
      best_out[b] = std::min_element(distances.begin(), distances.end())->second;
    }
  }
  return out;
}

torch::Tensor classification_regression_loss(const torch::Tensor& logits, const torch::Tensor& trajectories,
                                             const torch::Tensor& best, const torch::Tensor& future,
                                             double regression_weight) {
  const auto device = logits.device();
  const torch::Tensor target = best.to(device, torch::kLong);
  const torch::Tensor classification = torch::nn::functional::cross_entropy(logits, target);
  if (regression_weight == 0.0) return classification;
  const std::int64_t batch = trajectories.size(0);
  const torch::Tensor rows = torch::arange(batch, torch::TensorOptions().dtype(torch::kLong).device(device));
  const torch::Tensor chosen = trajectories.index({rows, target});  // [B, T, 2]
  const torch::Tensor regression = torch::nn::functional::smooth_l1_loss(
      chosen, future.to(chosen.device()), torch::nn::functional::SmoothL1LossFuncOptions().reduction(torch::kMean));
  return classification + regression_weight * regression;
}

}  // namespace covernet::model
