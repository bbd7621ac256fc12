#include "covernet/eval/off_road.hpp"

#include <cmath>
#include <limits>
#include <set>
#include <utility>

#include "covernet/core/error.hpp"
#include "covernet/eval/detail/smoothing_spline.hpp"

namespace covernet::eval {

namespace {

// numpy's float64 -> int64 cast (x86 cvttsd2si): truncation toward zero; NaN and values
// out of range give INT64_MIN.
std::int64_t numpy_int(double v) {
  if (!(std::abs(v) < 9.2e18)) return std::numeric_limits<std::int64_t>::min();
  return static_cast<std::int64_t>(v);
}

}  // namespace

MaskPixel devkit_mask_pixel(double x_m, double y_m, double pixels_per_meter) {
  return {numpy_int(y_m * pixels_per_meter), numpy_int(x_m * pixels_per_meter)};
}

DevkitMaskDrivableArea::DevkitMaskDrivableArea(std::size_t rows, std::size_t cols, std::vector<bool> drivable,
                                               double pixels_per_meter)
    : rows_(rows), cols_(cols), drivable_(std::move(drivable)), pixels_per_meter_(pixels_per_meter) {
  if (drivable_.size() != rows_ * cols_) {
    throw InputError("drivable-area mask holds " + std::to_string(drivable_.size()) + " pixels, expected " +
                     std::to_string(rows_) + " x " + std::to_string(cols_));
  }
  if (!(pixels_per_meter_ > 0.0)) {
    throw InputError("drivable-area mask resolution " + std::to_string(pixels_per_meter_) +
                     " px/m: must be positive");
  }
}

bool DevkitMaskDrivableArea::contains(double x_m, double y_m) const {
  const MaskPixel px = devkit_mask_pixel(x_m, y_m, pixels_per_meter_);
  if (px.row < 0 || px.col < 0) return false;
  if (static_cast<std::uint64_t>(px.row) >= rows_ || static_cast<std::uint64_t>(px.col) >= cols_) return false;
  return drivable_[static_cast<std::size_t>(px.row) * cols_ + static_cast<std::size_t>(px.col)];
}

std::string OffRoadOptions::validate() const {
  if (number_of_points < 2) return "number_of_points = " + std::to_string(number_of_points) + ": must be at least 2";
  if (!(smoothing_m2 >= 0.0) || !std::isfinite(smoothing_m2)) {
    return "smoothing_m2 = " + std::to_string(smoothing_m2) + ": must be finite and >= 0";
  }
  return "";
}

std::vector<geometry::Vec2> off_road_test_points(const predict::Trajectory& mode, const OffRoadOptions& options) {
  if (const std::string problem = options.validate(); !problem.empty()) {
    throw InputError("OffRoadOptions." + problem);
  }
  // Exact repeats dropped, order kept (the devkit's loop over tuple(row)).
  std::set<std::pair<double, double>> seen;
  std::vector<geometry::Vec2> unique;
  for (const auto& v : mode) {
    if (seen.insert({v.x, v.y}).second) unique.push_back(v);
  }
  if (unique.size() <= 3) return unique;
  const ParametricSpline spline = fit_parametric_spline(unique, 3, options.smoothing_m2);
  return evaluate_spline(spline, linspace01(options.number_of_points));
}

bool mode_off_road(const predict::Trajectory& mode, const DrivableArea& area, const OffRoadOptions& options) {
  for (const auto& v : off_road_test_points(mode, options)) {
    if (!area.contains(v.x, v.y)) return true;
  }
  return false;
}

double off_road_rate(const predict::Prediction& prediction, const DrivableArea& area, const OffRoadOptions& options) {
  if (prediction.modes.empty()) throw InputError("prediction " + prediction.token() + " has no modes");
  std::size_t violations = 0;
  for (const auto& mode : prediction.modes) violations += mode_off_road(mode, area, options) ? 1 : 0;
  return static_cast<double>(violations) / static_cast<double>(prediction.modes.size());
}

}  // namespace covernet::eval
