#pragma once
// The CoverNet input raster (paper §3.1, Fig. 2): a bird's-eye RGB image in the agent
// frame — the target agent at row 400, column 250 of a 500x500 image at 0.1 m/px,
// heading up — with the map layers of the devkit's StaticLayerRasterizer and the agents
// of its AgentBoxesWithFadedHistory, combined as its Rasterizer does.
//
// Two paths: the fast one draws straight into the agent frame (the training default);
// `devkit_parity` repeats the devkit's intermediate steps (its larger canvas, the
// rotation of the agent layer) where pixel parity with the devkit needs them.

#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "covernet/data/nuscenes/tables.hpp"
#include "covernet/raster/raster_options.hpp"

namespace covernet::raster {

// An 8-bit RGB image, row-major, rgb.size() == rows * cols * 3.
struct Image {
  int rows = 0, cols = 0;
  std::vector<std::uint8_t> rgb;
};

class Rasterizer {
 public:
  // Maps are read from tables.dataroot()/maps/expansion/<map>.json when first needed
  // and indexed once. `tables` must outlive the rasterizer.
  Rasterizer(const data::nuscenes::Tables& tables, RasterOptions params);
  ~Rasterizer();
  Rasterizer(Rasterizer&&) noexcept;
  Rasterizer& operator=(Rasterizer&&) noexcept;

  const RasterOptions& params() const { return params_; }

  // The raster of agent token "<instance>_<sample>". Thread-safe. Throws InputError for an
  // unknown token or an unreadable map.
  Image render(const std::string& agent_token) const;
  // The same into a caller's buffer of params().rows() * cols() * 3 bytes (no allocation
  // on the hot path of a training loader).
  void render_into(const std::string& agent_token, std::span<std::uint8_t> rgb) const;
  // The same with history_s seconds of faded history in place of params().history_s (a
  // training loader's history dropout draws some rasters with none), from the same map
  // cache. std::invalid_argument for a history_s that is negative or not finite.
  void render_into(const std::string& agent_token, std::span<std::uint8_t> rgb, double history_s) const;

 private:
  struct Impl;
  void render_with(const RasterOptions& params, const std::string& agent_token, std::span<std::uint8_t> rgb) const;
  RasterOptions params_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace covernet::raster
