#include "covernet/trajset/trajectory_set.hpp"

#include <cmath>
#include <stdexcept>

#include "covernet/core/error.hpp"

namespace covernet::trajset {

TrajectorySet::TrajectorySet(std::size_t k, std::size_t horizon, std::vector<float> xy)
    : size_(k), horizon_(horizon), xy_(std::move(xy)) {
  if (xy_.size() != k * horizon * 2) {
    throw InputError("TrajectorySet: " + std::to_string(xy_.size()) + " values cannot be [" +
                     std::to_string(k) + ", " + std::to_string(horizon) + ", 2]");
  }
}

TrajectorySet TrajectorySet::subset(std::span<const std::size_t> indices) const {
  std::vector<float> xy;
  xy.reserve(indices.size() * stride());
  for (std::size_t i : indices) {
    if (i >= size_) {
      throw std::out_of_range("TrajectorySet::subset: index " + std::to_string(i) +
                              " >= size " + std::to_string(size_));
    }
    const auto t = trajectory(i);
    xy.insert(xy.end(), t.begin(), t.end());
  }
  return TrajectorySet(indices.size(), horizon_, std::move(xy));
}

void TrajectorySet::check_finite(const std::string& where) const {
  for (std::size_t n = 0; n < xy_.size(); ++n) {
    if (!std::isfinite(xy_[n])) {
      const std::size_t i = n / stride(), t = (n % stride()) / 2;
      throw InputError(located(where, "trajectory " + std::to_string(i) + ", point " +
                                          std::to_string(t) + ", " + (n % 2 ? "y" : "x") +
                                          " is " + (std::isnan(xy_[n]) ? "NaN" : "infinite")));
    }
  }
}

}  // namespace covernet::trajset
