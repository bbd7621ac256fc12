#pragma once
// Tests that draw a picture skip in a build without cairo (COVERNET_WITH_CAIRO=OFF), where
// viz::pictures_available() is false and drawing throws; what such a build does instead is
// tested on its own (Canvas.WithoutCairoRefusesAndSaysWhy, Report.WithoutPictures...).

#include <gtest/gtest.h>

#include "covernet/viz/canvas.hpp"

#define COVERNET_SKIP_WITHOUT_PICTURES()                                                   \
  do {                                                                                     \
    if (!::covernet::viz::pictures_available()) GTEST_SKIP() << "this build has no cairo"; \
  } while (false)
