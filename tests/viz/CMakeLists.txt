covernet_test(viz
  SOURCES canvas_test.cpp plot_test.cpp trajset_picture_test.cpp
  DEPS covernet::viz covernet::raster)
