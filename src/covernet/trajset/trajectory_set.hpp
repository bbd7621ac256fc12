#pragma once
// Trajectories in the agent frame (+y forward, +x right), T points after the present
// (the present itself excluded), metres. nuScenes: T = 12 at 2 Hz, 0.5 s .. 6.0 s.
// A TrajectorySet holds K of them as float32 [K, T, 2], C order — the layout of the
// .npy files numpy users read and write.

#include <cstddef>
#include <span>
#include <string>
#include <vector>

namespace covernet::trajset {

class TrajectorySet {
 public:
  TrajectorySet() = default;
  // `xy` holds k * horizon * 2 floats. Throws InputError when it does not.
  TrajectorySet(std::size_t k, std::size_t horizon, std::vector<float> xy);

  std::size_t size() const { return size_; }
  std::size_t horizon() const { return horizon_; }  // T, points per trajectory
  bool empty() const { return size_ == 0; }

  // The 2*T floats of trajectory i: x0, y0, x1, y1, ...
  std::span<const float> trajectory(std::size_t i) const {
    return {xy_.data() + i * stride(), stride()};
  }
  const float* data() const { return xy_.data(); }
  const std::vector<float>& values() const { return xy_; }
  std::size_t stride() const { return 2 * horizon_; }

  // The trajectories at `indices`, in that order.
  TrajectorySet subset(std::span<const std::size_t> indices) const;

  // Throws InputError "<where>: trajectory i, point t, x|y is NaN|inf" for the first
  // non-finite value: NaN must never reach a cover or a model silently.
  void check_finite(const std::string& where) const;

 private:
  std::size_t size_ = 0;
  std::size_t horizon_ = 0;
  std::vector<float> xy_;
};

}  // namespace covernet::trajset
