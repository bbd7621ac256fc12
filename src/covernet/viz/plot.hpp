#pragma once
// Line plots (the coverage curve of paper Fig. 5, training curves, metrics over the
// horizon): axes with nice ticks, grid, axis labels, a title and a legend.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "covernet/viz/canvas.hpp"

namespace covernet::viz {

struct LineSeries {
  std::string label;
  std::vector<double> x, y;  // same length; non-finite points are skipped
  std::optional<Color> color;  // default: palette(index)
  bool markers = true;
  bool dashed = false;
};

struct LinePlotOptions {
  int width_px = 800;
  int height_px = 560;
  std::string title;
  std::string x_label;
  std::string y_label;
  bool y_from_zero = true;  // include 0 in the y range
  bool log_y = false;       // log10 y axis (positive values only)
  // Legend corner: "upper right" | "upper left" | "lower left" | "lower right".
  std::string legend_at = "upper right";

  std::string validate() const;  // empty when valid
};

// Draws the plot. Throws std::invalid_argument for invalid options, series of unequal
// x/y length, or no finite point at all.
Canvas draw_line_plot(const std::vector<LineSeries>& series, const LinePlotOptions& options);

}  // namespace covernet::viz
