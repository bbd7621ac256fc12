// raster::write_raster_batch on the real mini dataroot: the .npy holds exactly the
// pixels of the PNGs (and of Rasterizer::render) in token order, numpy memory-maps it,
// and a failing token leaves no .npy behind. Skips without ../shared.

#include "covernet/raster/batch.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::raster {
namespace {

namespace fs = std::filesystem;
namespace ns = covernet::data::nuscenes;
using covernet::testing::shared_data;

class RasterBatch : public ::testing::Test {
 protected:
  void SetUp() override {
    if (!fs::exists(shared_data() / "nuscenes-mini-real/v1.0-mini")) {
      GTEST_SKIP() << "shared data absent: " << shared_data() / "nuscenes-mini-real";
    }
    dir_ = covernet::testing::temp_dir("raster_batch");
    tables_ = std::make_unique<ns::Tables>(ns::Tables::load(shared_data() / "nuscenes-mini-real", "v1.0-mini"));
    // A few tokens from two maps: mini_val's first, middle and last.
    const auto all = ns::load_prediction_split(shared_data() / "nuscenes-mini-real", "mini_val").tokens;
    tokens_ = {all.front(), all[all.size() / 2], all.back()};
  }
  void TearDown() override {
    if (!dir_.empty()) fs::remove_all(dir_);
  }
  fs::path out(const std::string& name) const {
    fs::create_directories(dir_ / name);
    return dir_ / name;
  }
  fs::path dir_;
  std::unique_ptr<ns::Tables> tables_;
  std::vector<std::string> tokens_;
};

TEST_F(RasterBatch, NpyEqualsThePngs) {
  for (const bool parity : {false, true}) {
    RasterOptions p;
    p.devkit_parity = parity;
    const Rasterizer r(*tables_, p);
    EXPECT_EQ(load_maps_of(r, *tables_, tokens_), 2u);
    BatchOptions o;
    o.threads = 2;
    const fs::path png_dir = out(parity ? "png_parity" : "png_fast"), npy_dir = out(parity ? "npy_p" : "npy_f");
    const BatchTimes png = write_raster_batch(r, tokens_, png_dir, o);
    o.format = RasterFormat::kNpy;
    const BatchTimes npy = write_raster_batch(r, tokens_, npy_dir, o);
    EXPECT_GT(png.render_seconds, 0.0);
    EXPECT_GT(npy.write_seconds, 0.0);
    EXPECT_EQ(npy.threads, 2);

    const std::string bytes = io::read_file(npy_dir / kNpyRastersFile);
    const std::size_t slice = 500u * 500u * 3u;
    ASSERT_EQ(bytes.size(), 128u + tokens_.size() * slice);
    EXPECT_EQ(bytes.substr(10, 69), "{'descr': '|u1', 'fortran_order': False, 'shape': (3, 500, 500, 3), }");
    std::string listed;
    for (std::size_t i = 0; i < tokens_.size(); ++i) {
      const Image from_png = read_png(png_dir / (tokens_[i] + ".png"));
      ASSERT_EQ(from_png.rgb.size(), slice);
      EXPECT_EQ(std::memcmp(bytes.data() + 128 + i * slice, from_png.rgb.data(), slice), 0)
          << "token " << i << (parity ? ", parity path" : ", fast path");
      EXPECT_EQ(from_png.rgb, r.render(tokens_[i]).rgb);
      listed += tokens_[i] + "\n";
    }
    EXPECT_EQ(io::read_file(npy_dir / kNpyTokensFile), listed);
  }
}

TEST_F(RasterBatch, NumpyMemoryMapsIt) {
  if (std::system("/usr/bin/python3 -c 'import numpy' >/dev/null 2>&1") != 0) {
    GTEST_SKIP() << "/usr/bin/python3 with numpy not available";
  }
  const Rasterizer r(*tables_, RasterOptions{});
  BatchOptions o;
  o.format = RasterFormat::kNpy;
  const fs::path dir = out("npy");
  write_raster_batch(r, tokens_, dir, o);
  const Image middle = r.render(tokens_[1]);
  // numpy's view of raster 1, pixel (400, 250) (the agent) and the sum of all its bytes.
  std::uint64_t total = 0;
  for (const std::uint8_t b : middle.rgb) total += b;
  const std::size_t agent = (400u * 500u + 250u) * 3u;
  const std::string check = "import numpy as np, sys; a = np.load('" + (dir / kNpyRastersFile).string() +
                            "', mmap_mode='r'); tokens = open('" + (dir / kNpyTokensFile).string() +
                            "').read().split(); "
                            "sys.exit(0 if isinstance(a, np.memmap) and a.shape == (3, 500, 500, 3) and "
                            "len(tokens) == 3 and tokens[1] == '" + tokens_[1] + "' and "
                            "list(a[1, 400, 250]) == [" + std::to_string(middle.rgb[agent]) + ", " +
                            std::to_string(middle.rgb[agent + 1]) + ", " + std::to_string(middle.rgb[agent + 2]) +
                            "] and int(a[1].sum(dtype=np.uint64)) == " + std::to_string(total) + " else 1)";
  EXPECT_EQ(std::system(("/usr/bin/python3 -c \"" + check + "\"").c_str()), 0);
}

TEST_F(RasterBatch, AFailingTokenLeavesNoNpy) {
  const Rasterizer r(*tables_, RasterOptions{});
  std::vector<std::string> tokens = tokens_;
  tokens.insert(tokens.begin() + 1, "0123456789abcdef0123456789abcdef_0123456789abcdef0123456789abcdef");
  BatchOptions o;
  o.format = RasterFormat::kNpy;
  const fs::path dir = out("bad");
  EXPECT_THROW(write_raster_batch(r, tokens, dir, o), InputError);
  EXPECT_TRUE(fs::is_empty(dir));
}

TEST(RasterBatchOptions, Validate) {
  BatchOptions o;
  EXPECT_EQ(o.validate(), "");
  o.threads = 0;
  EXPECT_NE(o.validate().find("threads"), std::string::npos);
  o.threads = 1;
  o.png_compression = 11;
  EXPECT_NE(o.validate().find("png_compression"), std::string::npos);
  EXPECT_EQ(parse_raster_format("npy"), RasterFormat::kNpy);
  EXPECT_EQ(parse_raster_format("png"), RasterFormat::kPng);
  EXPECT_FALSE(parse_raster_format("tiff"));
  EXPECT_EQ(raster_format_name(RasterFormat::kNpy), "npy");
}

}  // namespace
}  // namespace covernet::raster
