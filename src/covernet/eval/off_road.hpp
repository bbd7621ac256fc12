#pragma once
// The devkit's OffRoadRate (nuscenes/eval/prediction/metrics.py, class OffRoadRate): the
// fraction of a prediction's modes that are not entirely inside the drivable area.
//
// Per mode the devkit (1) keeps the mode's points that are not exact repeats of an
// earlier point, in order; (2) with 3 or fewer such points tests them as they are,
// otherwise fits scipy's parametric smoothing spline (splprep, k = 3, s = 0.1, chord-length
// parameters) and tests 200 points at uniform parameters in [0, 1] (splev); (3) turns each
// tested global point into the pixel (row = int(y * 10), col = int(x * 10)) of the map's
// whole drivable-area mask (10 px/m, row 0 at global y = 0, NOT flipped; int() truncates
// toward zero) and calls the mode off-road when any pixel is outside the mask or not
// drivable.
//
// The map itself stays behind DrivableArea so that the map layer can supply it.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "covernet/geometry/pose2.hpp"
#include "covernet/predict/prediction.hpp"

namespace covernet::eval {

// Whether a global point (metres) counts as drivable. An implementation that must match
// the devkit bit for bit tests the pixel devkit_mask_pixel(x, y) of the devkit's mask
// (see DevkitMaskDrivableArea); a point-in-polygon test agrees except within about a
// pixel (0.1 m) of the area's boundary.
class DrivableArea {
 public:
  virtual ~DrivableArea() = default;
  virtual bool contains(double x_m, double y_m) const = 0;
};

// The devkit's pixel of a global point at `pixels_per_meter`: numpy's astype("int") of
// y * ppm and x * ppm, i.e. truncation toward zero (so -0.05 m lands in pixel 0, inside
// the mask). Values too large for int64 come back as INT64_MIN (outside every mask).
struct MaskPixel {
  std::int64_t row = 0, col = 0;
};
MaskPixel devkit_mask_pixel(double x_m, double y_m, double pixels_per_meter = 10.0);

// A whole-map mask as the devkit holds it: rows x cols pixels, row-major, row index from
// global y, column index from global x, both at `pixels_per_meter`; true = drivable.
// The devkit builds it with NuScenesMap.get_map_mask(None, 0, ['drivable_area'], None):
// rows = round(map_height_m * 10), cols = round(map_width_m * 10), polygon vertices scaled
// by 10 px/m, rounded to integers (numpy round, half to even) and filled with
// cv2.fillPoly (exteriors 1, then holes 0).
class DevkitMaskDrivableArea final : public DrivableArea {
 public:
  DevkitMaskDrivableArea(std::size_t rows, std::size_t cols, std::vector<bool> drivable,
                         double pixels_per_meter = 10.0);
  bool contains(double x_m, double y_m) const override;

  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }

 private:
  std::size_t rows_, cols_;
  std::vector<bool> drivable_;
  double pixels_per_meter_;
};

struct OffRoadOptions {
  // Points tested per mode after the spline fit (devkit: 200).
  std::size_t number_of_points = 200;
  // splprep's smoothing condition s: the fitted spline's summed squared distance to the
  // points may be up to this (m^2; devkit 0.1).
  double smoothing_m2 = 0.1;

  std::string validate() const;  // empty when usable, else "<field> = <value>: <rule>"
};

// The points the devkit tests for one mode (steps 1 and 2 above), global frame.
std::vector<geometry::Vec2> off_road_test_points(const predict::Trajectory& mode,
                                                 const OffRoadOptions& options = {});

// Whether a mode leaves the drivable area at any tested point.
bool mode_off_road(const predict::Trajectory& mode, const DrivableArea& area,
                   const OffRoadOptions& options = {});

// The devkit's per-prediction OffRoadRate: off-road modes / all modes.
double off_road_rate(const predict::Prediction& prediction, const DrivableArea& area,
                     const OffRoadOptions& options = {});

}  // namespace covernet::eval
