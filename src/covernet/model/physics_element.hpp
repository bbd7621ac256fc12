#pragma once
// The physics element a CoverNet can add to its set (config "physics_element",
// docs/models.md "The physics element"): the constant-velocity-and-heading trajectory at
// each agent's present speed, in the agent frame (+x right, +y ahead, metres).
//
// It is the constant_velocity_heading baseline (predict/physics.hpp) seen from the agent:
// the baseline moves the agent along its heading at its speed, point i at time
// t_i = dt + i * dt (dt = 0.5 s, the nuScenes 2 Hz; t_i as the baseline computes it), so
// in the agent frame point i is (0, speed * t_i). The times come from the baseline's own
// function, so the two agree to float32 rounding (tests/model/physics_element_test.cpp).
// An unknown speed is 0 in the state (model_inputs.hpp's NaN policy) — the baseline's
// rule too — and the element then stays at the origin.

#include <cstdint>

#include <torch/torch.h>

namespace covernet::model {

// The nuScenes keyframe rate the learned models predict at (0.5 s between points).
inline constexpr int kModelFrequencyHz = 2;

// [T] float32 on the CPU: the baseline's times t_i, seconds, for `horizon` points at
// kModelFrequencyHz (horizon >= 1).
torch::Tensor constant_velocity_times(std::int64_t horizon);

// state [B, 6] (model_inputs.hpp), times [T] from constant_velocity_times -> [B, T, 2]
// float32 on `device`: row b is (0, state[b, 0] * t_i).
torch::Tensor constant_velocity_element(const torch::Tensor& state, const torch::Tensor& times,
                                        const torch::Device& device);

}  // namespace covernet::model
