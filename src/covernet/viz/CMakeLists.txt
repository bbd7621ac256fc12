# The Canvas draws with cairo where the build has it (COVERNET_WITH_CAIRO, the top-level
# CMakeLists.txt); elsewhere canvas_none.cpp's Canvas refuses with a message that says so,
# and the rest of viz (ticks, colours, layouts) is the same.
if(COVERNET_CAIRO_TARGET)
  set(canvas_backend canvas_cairo.cpp)
else()
  set(canvas_backend canvas_none.cpp)
endif()
covernet_library(viz
  SOURCES canvas.cpp ${canvas_backend} plot.cpp trajset_picture.cpp
  DEPS covernet::core covernet::io covernet::trajset ${COVERNET_CAIRO_TARGET})
