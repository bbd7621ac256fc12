#include "covernet/raster/png.hpp"

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::raster {

void write_png(const std::filesystem::path& path, const Image& image) {
  if (image.rows <= 0 || image.cols <= 0 ||
      image.rgb.size() != static_cast<std::size_t>(image.rows) * static_cast<std::size_t>(image.cols) * 3) {
    throw std::invalid_argument("write_png: image of " + std::to_string(image.rows) + " x " +
                                std::to_string(image.cols) + " with " + std::to_string(image.rgb.size()) + " bytes");
  }
  const cv::Mat rgb(image.rows, image.cols, CV_8UC3, const_cast<std::uint8_t*>(image.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  std::vector<std::uint8_t> bytes;
  if (!cv::imencode(".png", bgr, bytes)) throw InputError(located(path.string(), "PNG encoding failed"));
  io::write_file_atomic(path, [&](std::ostream& os) {
    os.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  });
}

Image read_png(const std::filesystem::path& path) {
  const std::string bytes = io::read_file(path);
  const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data()));
  const cv::Mat decoded = cv::imdecode(raw, cv::IMREAD_COLOR);  // BGR, 8-bit
  if (decoded.empty()) throw InputError(located(path.string(), "not a readable PNG image"));
  cv::Mat rgb;
  cv::cvtColor(decoded, rgb, cv::COLOR_BGR2RGB);
  Image image;
  image.rows = rgb.rows;
  image.cols = rgb.cols;
  image.rgb.assign(rgb.datastart, rgb.dataend);
  return image;
}

}  // namespace covernet::raster
