#pragma once
// Training-time augmentation of one sample (config/augmentation_config.hpp, docs/training.md
// "Augmentation"), free of libtorch: what a sample draws, and what the draw does to its
// raster, its future and its state. The training loader (loader.hpp) applies it to the
// fitted split only; validation and prediction never see it.
//
// The rigid transform T(p) = R(rotation) p + shift acts on the agent frame (+x right, +y
// ahead, metres; rotation counter-clockwise seen from above, about the agent). The future
// becomes T(future) and the raster is warped so that the map content at p appears at T(p):
// a future point drawn on the warped raster lands on the same map pixel as on the original.

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "covernet/config/augmentation_config.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/geometry/pose2.hpp"
#include "covernet/raster/raster_options.hpp"

namespace covernet::train {

// Where the agent frame lies in a raster, in OpenCV's pixel-centre coordinates (pixel
// (row r, col c) is centred on (c, r)): agent-frame point (x, y) at col = agent_col + x /
// res, row = agent_row - y / res (raster::Rasterizer's fast path; its devkit-parity path
// agrees within a pixel).
struct RasterGeometry {
  int rows = 0, cols = 0;
  double agent_row = 0.0, agent_col = 0.0;  // pixels
  double resolution_m_per_px = 0.0;

  // (col, row) of an agent-frame point, pixels.
  geometry::Vec2 pixel_of(geometry::Vec2 agent_m) const;
  std::string validate() const;  // empty when usable
};

// The agent at (ahead_m / res, left_m / res): row 400, col 250 at the defaults.
RasterGeometry raster_geometry(const raster::RasterOptions& options);

// What one sample gets.
struct SampleAugmentation {
  double rotation_rad = 0.0;  // counter-clockwise, about the agent
  geometry::Vec2 shift_m;     // applied after the rotation, agent frame
  bool drop_history = false;  // drawn with history_s = 0
  bool drop_state = false;    // acceleration and heading change rate unknown

  bool moves() const { return rotation_rad != 0.0 || shift_m.x != 0.0 || shift_m.y != 0.0; }
  // T(p) = R(rotation_rad) p + shift_m.
  geometry::Vec2 apply(geometry::Vec2 agent_m) const;
};

// The draw of sample `sample` (its index in the fitted split's sample list) in epoch
// `epoch`: a function of (seed, epoch, sample) alone, so it does not depend on the batch
// the sample falls in, the thread building it, the rank or a resume. All six uniforms
// are drawn whatever the options, so that turning one option on leaves the others' draws
// as they were.
SampleAugmentation draw_augmentation(const config::AugmentationConfig& options, std::uint64_t seed, int epoch,
                                     std::size_t sample);

// warp_raster's map from an output pixel (col, row) to the input pixel it shows:
// {a, b, c, d, e, f} with input col = a col + b row + c, input row = d col + e row + f
// (cv::warpAffine's WARP_INVERSE_MAP matrix, row-major).
std::array<double, 6> output_to_input_pixels(const RasterGeometry& geometry, const SampleAugmentation& draw);

// `in` (geometry.rows x cols x 3, RGB, row-major) as seen from the transformed frame,
// into `out` (the same size, not `in`): out at pixel_of(T(p)) = in at pixel_of(p). Nearest
// neighbour: the raster is flat colours (map layers, agent boxes, a few fade levels), and
// any blend would make colours no raster has; black (0) where the source lies outside.
void warp_raster(std::span<const std::uint8_t> in, std::span<std::uint8_t> out, const RasterGeometry& geometry,
                 const SampleAugmentation& draw);

// State dropout: acceleration and heading change rate unknown (0 with flag 0), as the
// devkit leaves them for a track too short to difference; speed kept.
data::ModelKinematics without_dynamics(data::ModelKinematics kinematics);

}  // namespace covernet::train
