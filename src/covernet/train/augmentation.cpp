#include "covernet/train/augmentation.hpp"

#include <cmath>
#include <numbers>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "covernet/core/random.hpp"

namespace covernet::train {

namespace {

// Streams of covernet::derive_seed for the augmentation draws ("augm"), per epoch then
// per sample.
constexpr std::uint64_t kAugmentDomain = 0x6175676d;
constexpr std::uint64_t kSampleDomain = 0x73616d70;

std::size_t image_bytes(const RasterGeometry& g) {
  return static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols) * 3;
}

}  // namespace

geometry::Vec2 RasterGeometry::pixel_of(geometry::Vec2 p) const {
  return {agent_col + p.x / resolution_m_per_px, agent_row - p.y / resolution_m_per_px};
}

std::string RasterGeometry::validate() const {
  if (rows < 1 || cols < 1) {
    return "raster geometry " + std::to_string(rows) + "x" + std::to_string(cols) + ": must be at least 1x1";
  }
  if (!(resolution_m_per_px > 0.0) || !std::isfinite(resolution_m_per_px)) {
    return "raster geometry: resolution " + std::to_string(resolution_m_per_px) + " m/px must be > 0";
  }
  if (!std::isfinite(agent_row) || !std::isfinite(agent_col)) return "raster geometry: the agent pixel is not finite";
  return "";
}

RasterGeometry raster_geometry(const raster::RasterOptions& o) {
  RasterGeometry g;
  g.rows = o.rows();
  g.cols = o.cols();
  g.agent_row = o.ahead_m / o.resolution_m_per_px;
  g.agent_col = o.left_m / o.resolution_m_per_px;
  g.resolution_m_per_px = o.resolution_m_per_px;
  return g;
}

geometry::Vec2 SampleAugmentation::apply(geometry::Vec2 p) const {
  const double c = std::cos(rotation_rad), s = std::sin(rotation_rad);
  return {c * p.x - s * p.y + shift_m.x, s * p.x + c * p.y + shift_m.y};
}

SampleAugmentation draw_augmentation(const config::AugmentationConfig& o, std::uint64_t seed, int epoch,
                                     std::size_t sample) {
  Random random(derive_seed(derive_seed(seed, kAugmentDomain, static_cast<std::uint64_t>(epoch)), kSampleDomain,
                            static_cast<std::uint64_t>(sample)));
  // Always six uniforms in this order (see the header).
  const double u_transform = random.uniform(), u_rotation = random.uniform(), u_lateral = random.uniform(),
               u_longitudinal = random.uniform(), u_history = random.uniform(), u_state = random.uniform();
  SampleAugmentation a;
  if (o.transforms() && u_transform < o.transform_probability) {
    const double max_rad = o.max_rotation_deg * std::numbers::pi / 180.0;
    a.rotation_rad = (2.0 * u_rotation - 1.0) * max_rad;
    a.shift_m = {(2.0 * u_lateral - 1.0) * o.max_shift_lateral_m, (2.0 * u_longitudinal - 1.0) * o.max_shift_longitudinal_m};
  }
  a.drop_history = u_history < o.history_dropout;
  a.drop_state = u_state < o.state_dropout;
  return a;
}

std::array<double, 6> output_to_input_pixels(const RasterGeometry& g, const SampleAugmentation& a) {
  // An output pixel (c', r') shows agent-frame point p' = ((c' - c0) res, (r0 - r') res);
  // it comes from p = R^T (p' - shift), at input pixel (c0 + p.x / res, r0 - p.y / res).
  // Expanded, with cs, sn the cosine and sine of the rotation:
  //   c = cs c' - sn r' + c0 - cs c0 + sn r0 - (cs sx + sn sy) / res
  //   r = sn c' + cs r' + r0 - sn c0 - cs r0 + (cs sy - sn sx) / res
  const double cs = std::cos(a.rotation_rad), sn = std::sin(a.rotation_rad);
  const double c0 = g.agent_col, r0 = g.agent_row, res = g.resolution_m_per_px;
  const double sx = a.shift_m.x, sy = a.shift_m.y;
  return {cs, -sn, c0 - cs * c0 + sn * r0 - (cs * sx + sn * sy) / res,
          sn, cs,  r0 - sn * c0 - cs * r0 + (cs * sy - sn * sx) / res};
}

void warp_raster(std::span<const std::uint8_t> in, std::span<std::uint8_t> out, const RasterGeometry& g,
                 const SampleAugmentation& a) {
  if (in.size() != image_bytes(g) || out.size() != image_bytes(g)) {
    throw std::invalid_argument("warp_raster: buffers of " + std::to_string(in.size()) + " and " +
                                std::to_string(out.size()) + " bytes, need rows * cols * 3 = " +
                                std::to_string(image_bytes(g)));
  }
  if (in.data() == out.data()) throw std::invalid_argument("warp_raster: `out` must not be `in`");
  const auto m = output_to_input_pixels(g, a);
  const cv::Mat src(g.rows, g.cols, CV_8UC3, const_cast<std::uint8_t*>(in.data()));
  cv::Mat dst(g.rows, g.cols, CV_8UC3, out.data());
  const cv::Mat map = (cv::Mat_<double>(2, 3) << m[0], m[1], m[2], m[3], m[4], m[5]);
  cv::warpAffine(src, dst, map, dst.size(), cv::INTER_NEAREST | cv::WARP_INVERSE_MAP, cv::BORDER_CONSTANT,
                 cv::Scalar::all(0));
}

data::ModelKinematics without_dynamics(data::ModelKinematics k) {
  k.acceleration_mps2 = 0.0f;
  k.acceleration_valid = 0.0f;
  k.heading_change_rate_radps = 0.0f;
  k.heading_change_rate_valid = 0.0f;
  return k;
}

}  // namespace covernet::train
