#pragma once
// The machinery of dynamic_set.hpp's materialisation rule: the speed knots, the
// interpolation between them, and the table of knot trajectories that pruning and
// materialisation share (so that both compute the same floats).

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

#include "covernet/trajset/bicycle_model.hpp"
#include "covernet/trajset/dynamic_set.hpp"

namespace covernet::trajset::detail {

// The speed of knot k, m/s (dynamic_set.hpp's rule).
double knot_speed(std::size_t knot, int knots_per_octave);

// Knot k with knot_speed(k) <= v < knot_speed(k + 1), and the weight of knot k + 1.
// `speed_mps` >= 0.
struct SpeedKnot {
  std::size_t knot = 0;
  float weight = 0.0f;
};
SpeedKnot speed_knot(float speed_mps, int knots_per_octave);

// out[i] = a[i] + w * (b[i] - a[i]) in float32: the materialisation arithmetic.
inline void interpolate(const float* a, const float* b, float w, float* out, std::size_t n) {
  for (std::size_t i = 0; i < n; ++i) out[i] = a[i] + w * (b[i] - a[i]);
}

// Throws InputError when `speed_mps` is negative or not finite.
void check_speed(double speed_mps);
// The same for every speed of a list, one per `item` ("candidate", "trajectory"): the
// message names the list and the index, "speeds: candidate 3: speed_mps = -1: must be
// finite and >= 0".
void check_speeds(std::span<const float> speeds_mps, const char* item);

// The knot trajectories of profiles at the knots a set of speeds needs, planar
// (T x values, then T y values) per (profile, knot).
class ProfileTable {
 public:
  // Integrates every profile at every knot needed by `speeds_mps` (k and k+1 of each),
  // in parallel: profiles x knots x T x 8 bytes. Throws InputError for an invalid model
  // or profile, a negative or non-finite speed, or a table over 4 GiB.
  ProfileTable(const DynamicSetModel& model, const std::vector<ControlProfile>& profiles,
               std::span<const float> speeds_mps);

  std::size_t profile_count() const { return profile_count_; }
  std::size_t horizon() const { return horizon_; }
  const DynamicSetModel& model() const { return model_; }
  // Planar 2*T floats of `profile` at knot `knot`; the knot must be one the table holds.
  const float* knot_trajectory(std::size_t profile, std::size_t knot) const {
    return &values_[(profile * slots_ + static_cast<std::size_t>(slot_of_knot_[knot])) * 2 * horizon_];
  }
  bool has_knot(std::size_t knot) const {
    return knot < slot_of_knot_.size() && slot_of_knot_[knot] >= 0;
  }
  double seconds() const { return seconds_; }

 private:
  DynamicSetModel model_;
  std::size_t profile_count_ = 0;
  std::size_t horizon_ = 0;
  std::size_t slots_ = 0;
  std::vector<std::int32_t> slot_of_knot_;  // knot -> slot, -1 when absent
  std::vector<float> values_;                 // [profile][slot][2T] planar
  double seconds_ = 0.0;
};

}  // namespace covernet::trajset::detail
