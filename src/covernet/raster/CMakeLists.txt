find_package(OpenCV REQUIRED COMPONENTS core imgproc)
find_package(ZLIB REQUIRED)  # png.cpp: covernet's own PNG encoder and decoder
covernet_library(raster
  SOURCES raster_options.cpp rasterizer.cpp colors.cpp polygon_clip.cpp exact_warp.cpp png.cpp png_decode.cpp run_deflate.cpp
          label_paint.cpp lane_stroke.cpp batch.cpp
  DEPS covernet::core covernet::io covernet::geometry covernet::data opencv_core opencv_imgproc ZLIB::ZLIB)
target_include_directories(covernet_raster SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
