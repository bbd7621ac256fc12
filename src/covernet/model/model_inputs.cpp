#include "covernet/model/model_inputs.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <numeric>
#include <sstream>

#include "covernet/core/error.hpp"
#include "covernet/trajset/set_file.hpp"
#include "covernet/trajset/set_io.hpp"

namespace covernet::model {

namespace {

const char* kColumnNames[kStateDim] = {"speed", "acceleration", "yaw rate",
                                       "speed valid", "acceleration valid", "yaw rate valid"};

// The NaN policy for one row of 6 floats; empty when the row is fine.
std::string row_problem(const float* r) {
  for (int c = 0; c < kStateDim; ++c) {
    if (!std::isfinite(r[c])) return std::string(kColumnNames[c]) + " is " + (std::isnan(r[c]) ? "NaN" : "infinite");
  }
  for (int c = 0; c < 3; ++c) {
    const float flag = r[3 + c];
    if (flag != 0.0f && flag != 1.0f) return std::string(kColumnNames[3 + c]) + " flag is " + std::to_string(flag) + ", not 0 or 1";
    if (flag == 0.0f && r[c] != 0.0f) {
      return std::string(kColumnNames[c]) + " is " + std::to_string(r[c]) + " while marked unknown (must be 0)";
    }
  }
  if (r[0] < 0.0f) return "speed is negative (" + std::to_string(r[0]) + " m/s)";
  return {};
}

}  // namespace

torch::Tensor state_tensor(std::span<const data::ModelKinematics> kinematics) {
  const auto batch = static_cast<std::int64_t>(kinematics.size());
  torch::Tensor out = torch::empty({batch, kStateDim}, torch::kFloat32);
  float* p = out.data_ptr<float>();
  for (std::int64_t b = 0; b < batch; ++b) {
    const data::ModelKinematics& k = kinematics[static_cast<std::size_t>(b)];
    float* r = p + b * kStateDim;
    r[0] = k.speed_mps, r[1] = k.acceleration_mps2, r[2] = k.heading_change_rate_radps;
    r[3] = k.speed_valid, r[4] = k.acceleration_valid, r[5] = k.heading_change_rate_valid;
    if (const std::string problem = row_problem(r); !problem.empty()) {
      throw InputError("state row " + std::to_string(b) + ": " + problem);
    }
  }
  return out;
}

void check_state(const torch::Tensor& state, const std::string& where) {
  if (state.dim() != 2 || state.size(1) != kStateDim || state.scalar_type() != torch::kFloat32) {
    std::ostringstream os;
    os << "state: expected [B, " << kStateDim << "] float32, got " << state.sizes() << " " << state.dtype();
    throw InputError(located(where, os.str()));
  }
  const torch::Tensor s = state.detach().to(torch::kCPU).contiguous();
  const float* p = s.data_ptr<float>();
  for (std::int64_t b = 0; b < s.size(0); ++b) {
    if (const std::string problem = row_problem(p + b * kStateDim); !problem.empty()) {
      throw InputError(located(where, "state row " + std::to_string(b) + ": " + problem));
    }
  }
}

namespace {

bool has_extension(const std::filesystem::path& path, const char* ext) {
  std::string e = path.extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e == ext;
}

torch::Tensor to_tensor(const trajset::TrajectorySet& set) {
  return torch::from_blob(const_cast<float*>(set.data()),
                          {static_cast<std::int64_t>(set.size()), static_cast<std::int64_t>(set.horizon()), 2},
                          torch::kFloat32)
      .clone();
}

}  // namespace

ModelTrajectorySet ModelTrajectorySet::fixed(trajset::TrajectorySet set) {
  set.check_finite("trajectory set");
  ModelTrajectorySet out;
  out.fixed_ = to_tensor(set);
  out.size_ = static_cast<std::int64_t>(set.size());
  out.horizon_ = static_cast<std::int64_t>(set.horizon());
  return out;
}

ModelTrajectorySet ModelTrajectorySet::dynamic(trajset::DynamicSet set, std::size_t max_size) {
  return speed_conditioned(trajset::SpeedConditionedSet::from_dynamic_set(std::move(set)), max_size);
}

ModelTrajectorySet ModelTrajectorySet::speed_conditioned(trajset::SpeedConditionedSet set, std::size_t max_size) {
  if (const std::string problem = set.validate(); !problem.empty()) throw InputError("trajectory set: " + problem);
  ModelTrajectorySet out;
  const std::size_t largest = set.max_size();
  out.size_ = static_cast<std::int64_t>(max_size > 0 ? std::min(max_size, largest) : largest);
  out.horizon_ = static_cast<std::int64_t>(set.horizon());
  for (const trajset::DynamicSet& bin : set.bins) {
    if (bin.size() < static_cast<std::size_t>(out.size_)) out.can_pad_ = true;
  }
  out.state_set_ = std::make_shared<const trajset::SpeedConditionedSet>(std::move(set));
  return out;
}

ModelTrajectorySet ModelTrajectorySet::load(const std::filesystem::path& path, std::size_t horizon,
                                            std::size_t max_size) {
  const std::string where = path.string();
  ModelTrajectorySet out;
  std::size_t k = 0, t = 0;
  if (has_extension(path, ".json")) {
    trajset::SpeedConditionedSet set = trajset::read_speed_conditioned_set(path);
    k = set.max_size(), t = set.horizon();
    if (k > 0 && t == horizon && max_size <= k) out = speed_conditioned(std::move(set), max_size);
  } else {
    trajset::TrajectorySet set = trajset::read_trajectory_set(path);
    k = set.size(), t = set.horizon();
    if (k > 0 && t == horizon && max_size <= k) {
      if (max_size > 0 && max_size < k) {
        std::vector<std::size_t> first(max_size);
        std::iota(first.begin(), first.end(), std::size_t{0});
        set = set.subset(first);
      }
      set.check_finite(where);
      out = fixed(std::move(set));
    }
  }
  if (k == 0) throw InputError(located(where, "the trajectory set holds no trajectories"));
  if (t != horizon) {
    throw InputError(located(where, "trajectories have " + std::to_string(t) + " points, the model predicts " +
                                        std::to_string(horizon) + " (horizon_points)"));
  }
  if (max_size > k) {
    throw InputError(located(where, "the set holds " + std::to_string(k) + " trajectories, " +
                                        std::to_string(max_size) + " asked for (num_modes)"));
  }
  return out;
}

ModelTrajectorySet ModelTrajectorySet::prefix(std::int64_t n) const {
  if (n < 0 || n > size_) throw std::invalid_argument("ModelTrajectorySet::prefix: " + std::to_string(n) + " of " + std::to_string(size_));
  ModelTrajectorySet out;
  out.size_ = n;
  out.horizon_ = horizon_;
  out.state_set_ = state_set_;
  if (state_set_) {
    for (const trajset::DynamicSet& bin : state_set_->bins) {
      if (bin.size() < static_cast<std::size_t>(n)) out.can_pad_ = true;
    }
  } else {
    out.fixed_ = fixed_.narrow(0, 0, n).clone();
  }
  return out;
}

torch::Tensor ModelTrajectorySet::materialise(float speed_mps) const {
  if (!state_set_) throw std::logic_error("ModelTrajectorySet::materialise on a fixed set");
  if (!std::isfinite(speed_mps) || speed_mps < 0.0f) {
    throw InputError("dynamic trajectory set: speed " + std::to_string(speed_mps) + " m/s is not finite and >= 0");
  }
  const auto bits = std::bit_cast<std::uint32_t>(speed_mps);
  {
    std::lock_guard lock(cache_->mutex);
    if (const auto it = cache_->by_speed_bits.find(bits); it != cache_->by_speed_bits.end()) return it->second;
  }
  std::vector<float> padded = state_set_->materialise_padded({&speed_mps, 1}, static_cast<std::size_t>(size_));
  torch::Tensor t = torch::from_blob(padded.data(), {size_, horizon_, 2}, torch::kFloat32).clone();
  if (!torch::isfinite(t).all().item<bool>()) {
    throw InputError("dynamic trajectory set: non-finite trajectory at speed " + std::to_string(speed_mps) + " m/s");
  }
  std::lock_guard lock(cache_->mutex);
  if (cache_->by_speed_bits.size() >= 4096) cache_->by_speed_bits.clear();  // bounded memory
  cache_->by_speed_bits.emplace(bits, t);
  return t;
}

torch::Tensor ModelTrajectorySet::for_batch(const torch::Tensor& state, const torch::Device& device) const {
  const std::int64_t batch = state.size(0);
  if (!state_set_) return fixed_.to(device).unsqueeze(0).expand({batch, size_, horizon_, 2});
  const torch::Tensor speeds_t = state.detach().to(torch::kCPU, torch::kFloat32).select(1, 0).contiguous();
  // Cached by bit pattern, -0.0 taken as +0.0 (they are the same speed and must share a row).
  std::vector<float> speeds(speeds_t.data_ptr<float>(), speeds_t.data_ptr<float>() + batch);
  for (float& v : speeds) v = v == 0.0f ? 0.0f : v;
  std::vector<torch::Tensor> rows(static_cast<std::size_t>(batch));
  std::vector<float> missing;  // speeds not cached yet, each once
  {
    std::lock_guard lock(cache_->mutex);
    for (std::int64_t b = 0; b < batch; ++b) {
      const float v = speeds[b];
      if (!std::isfinite(v) || v < 0.0f) {
        throw InputError("dynamic trajectory set: state row " + std::to_string(b) + ": speed " + std::to_string(v) +
                         " m/s is not finite and >= 0");
      }
      const auto it = cache_->by_speed_bits.find(std::bit_cast<std::uint32_t>(v));
      if (it != cache_->by_speed_bits.end()) rows[static_cast<std::size_t>(b)] = it->second;
      else if (std::find(missing.begin(), missing.end(), v) == missing.end()) missing.push_back(v);
    }
  }
  if (!missing.empty()) {
    // All missing speeds at once: trajset integrates each profile once per knot they need.
    const std::vector<float> all = state_set_->materialise_padded(missing, static_cast<std::size_t>(size_));
    const std::size_t per_set = static_cast<std::size_t>(size_) * 2 * static_cast<std::size_t>(horizon_);
    std::vector<std::pair<std::uint32_t, torch::Tensor>> made;
    for (std::size_t m = 0; m < missing.size(); ++m) {
      const float v = missing[m];
      // The first size_ elements of the agent's bin (profiles first, then the fixed
      // part), padded.
      torch::Tensor t = torch::from_blob(const_cast<float*>(all.data() + m * per_set), {size_, horizon_, 2},
                                         torch::kFloat32)
                            .clone();
      if (!torch::isfinite(t).all().item<bool>()) {
        throw InputError("dynamic trajectory set: non-finite trajectory at speed " + std::to_string(v) + " m/s");
      }
      made.emplace_back(std::bit_cast<std::uint32_t>(v), t);
    }
    std::lock_guard lock(cache_->mutex);
    if (cache_->by_speed_bits.size() + made.size() > 4096) cache_->by_speed_bits.clear();  // bounded memory
    for (auto& [bits, t] : made) cache_->by_speed_bits.emplace(bits, t);
    for (std::int64_t b = 0; b < batch; ++b) {
      if (!rows[static_cast<std::size_t>(b)].defined()) {
        for (const auto& [bits, t] : made) {
          if (bits == std::bit_cast<std::uint32_t>(speeds[b])) rows[static_cast<std::size_t>(b)] = t;
        }
      }
    }
  }
  return torch::stack(rows).to(device);
}

torch::Tensor ModelTrajectorySet::padding_mask(const torch::Tensor& state, const torch::Device& device) const {
  if (!can_pad_) return {};
  const torch::Tensor speeds = state.detach().to(torch::kCPU, torch::kFloat32).select(1, 0).contiguous();
  const std::int64_t batch = speeds.size(0);
  torch::Tensor mask = torch::zeros({batch, size_}, torch::kBool);
  auto m = mask.accessor<bool, 2>();
  const float* v = speeds.data_ptr<float>();
  for (std::int64_t b = 0; b < batch; ++b) {
    const auto real = static_cast<std::int64_t>(state_set_->size_at(v[b]));
    for (std::int64_t k = real; k < size_; ++k) m[b][k] = true;
  }
  return mask.to(device);
}

}  // namespace covernet::model
