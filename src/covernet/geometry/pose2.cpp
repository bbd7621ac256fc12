#include "covernet/geometry/pose2.hpp"

#include <numbers>

namespace covernet::geometry {

double wrap_angle(double angle_rad) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle_rad + std::numbers::pi, two_pi);
  if (a < 0) a += two_pi;
  return a - std::numbers::pi;
}

}  // namespace covernet::geometry
