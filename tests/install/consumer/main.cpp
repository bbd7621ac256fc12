// A program outside covernet's tree, built against an installed covernet (tests/install):
// it uses trajset (greedy cover), geometry (agent frame), raster (PNG encoder: zlib) and
// viz (a cairo canvas), and checks results worked out by hand. Exit 0 when all agree.

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <exception>
#include <numbers>
#include <vector>

#include "covernet/geometry/frames.hpp"
#include "covernet/raster/png.hpp"
#include "covernet/trajset/fixed_cover.hpp"
#include "covernet/trajset/trajectory_set.hpp"
#include "covernet/viz/canvas.hpp"

namespace {

int failures = 0;

void check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "consumer: FAILED: %s\n", what);
    ++failures;
  }
}

bool near(double a, double b) { return std::abs(a - b) < 1e-9; }

void check_greedy_cover() {
  // Five straight trajectories of two points, (x, 1) and (x, 2), at x = 0, 1, 2, 5, 5.5.
  // Their max point-wise distance is |x_a - x_b|, so at epsilon 1 m candidate 1 covers
  // {0, 1, 2}, and 3 and 4 cover {3, 4} each. The greedy picks 1 (three uncovered), then
  // the tie between 3 and 4 goes to the lower index: chosen = {1, 3}. Neighbour pairs,
  // self included: 2 + 3 + 2 + 2 + 2 = 11.
  const std::vector<float> xs{0.0f, 1.0f, 2.0f, 5.0f, 5.5f};
  std::vector<float> xy;
  for (float x : xs) {
    xy.insert(xy.end(), {x, 1.0f, x, 2.0f});
  }
  const covernet::trajset::TrajectorySet candidates(xs.size(), 2, std::move(xy));
  covernet::trajset::FixedCoverOptions options;
  options.epsilon_m = 1.0;
  options.show_progress = false;
  const auto result = covernet::trajset::greedy_cover(candidates, options);
  check(result.chosen == std::vector<std::size_t>{1, 3}, "greedy cover picks {1, 3}");
  check(result.n_candidates == 5, "greedy cover counts 5 candidates");
  check(result.neighbor_pairs == 11, "greedy cover counts 11 neighbour pairs");
  std::printf("greedy cover: chosen");
  for (std::size_t i : result.chosen) std::printf(" %zu", i);
  std::printf(", %llu neighbour pairs\n", static_cast<unsigned long long>(result.neighbor_pairs));
}

void check_agent_frame() {
  // An agent at (10, 20) heading north (yaw pi/2): +y of its frame points north, +x (its
  // right) east. 5 m north of it is (0, 5); 1 m east is (1, 0).
  const covernet::geometry::AgentFrame frame({10.0, 20.0}, std::numbers::pi / 2);
  const auto ahead = frame.to_local({10.0, 25.0});
  const auto right = frame.to_local({11.0, 20.0});
  check(near(ahead.x, 0.0) && near(ahead.y, 5.0), "5 m north is (0, 5) in the agent frame");
  check(near(right.x, 1.0) && near(right.y, 0.0), "1 m east is (1, 0) in the agent frame");
  const auto back = frame.to_global({1.0, 0.0});
  check(near(back.x, 11.0) && near(back.y, 20.0), "(1, 0) maps back to (11, 20)");
  std::printf("agent frame: ahead (%.3f, %.3f), right (%.3f, %.3f)\n", ahead.x, ahead.y, right.x, right.y);
}

void check_png() {
  // A 2 x 1 RGB image through zlib's deflate (level 6): the PNG signature and the IHDR
  // chunk's width and height come first.
  covernet::raster::Image image;
  image.rows = 1;
  image.cols = 2;
  image.rgb = {255, 0, 0, 0, 0, 255};
  std::vector<std::uint8_t> png;
  covernet::raster::encode_png(image, 6, png);
  const std::vector<std::uint8_t> signature{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  check(png.size() > 33 && std::vector<std::uint8_t>(png.begin(), png.begin() + 8) == signature,
        "encode_png writes the PNG signature");
  check(png.size() > 24 && png[19] == 2 && png[23] == 1, "encode_png writes width 2, height 1");
  std::printf("png: %zu bytes\n", png.size());
}

void check_canvas() {
  // A cairo canvas filled with its background colour; a library installed without cairo
  // says so instead (viz::pictures_available) and its Canvas refuses.
  if (!covernet::viz::pictures_available()) {
    bool refused = false;
    try {
      covernet::viz::Canvas canvas(4, 3);
    } catch (const std::exception&) {
      refused = true;
    }
    check(refused, "a Canvas without cairo is refused");
    std::printf("canvas: this install has no cairo\n");
    return;
  }
  covernet::viz::Canvas canvas(4, 3, covernet::viz::colors::kBlack);
  canvas.rectangle({0, 0}, 2, 3, covernet::viz::colors::kWhite);
  const auto left = canvas.pixel(0, 0);
  const auto right = canvas.pixel(3, 2);
  check(canvas.width() == 4 && canvas.height() == 3, "canvas is 4 x 3");
  check(left.r > 0.99 && left.g > 0.99 && left.b > 0.99, "canvas pixel (0, 0) is white");
  check(right.r < 0.01 && right.g < 0.01 && right.b < 0.01, "canvas pixel (3, 2) is black");
}

}  // namespace

int main() {
  check_greedy_cover();
  check_agent_frame();
  check_png();
  check_canvas();
  if (failures > 0) {
    std::fprintf(stderr, "consumer: %d check(s) failed\n", failures);
    return 1;
  }
  std::printf("consumer: all checks passed\n");
  return 0;
}
