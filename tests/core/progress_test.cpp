#include "covernet/core/progress.hpp"

#include <gtest/gtest.h>

namespace covernet {
namespace {

TEST(ProgressLine, ShowsCountPercentRateAndEta) {
  // 250 of 1000 in 5 s: 50/s, 750 left -> 15 s.
  EXPECT_EQ(format_progress_line("cover", 250, 1000, 5.0, false),
            "cover  250/1000 (25%)  50/s  5.0 s  ETA 15 s");
}

TEST(ProgressLine, FinalLineHasNoEta) {
  EXPECT_EQ(format_progress_line("cover", 1000, 1000, 4.0, true),
            "cover  1000/1000 (100%)  250/s  4.0 s");
}

TEST(ProgressLine, UnknownTotalShowsCountAndRate) {
  EXPECT_EQ(format_progress_line("reading", 30, 0, 2.0, false), "reading  30  15/s  2.0 s");
}

TEST(ProgressLine, NoRateBeforeAnyTimePassed) {
  EXPECT_EQ(format_progress_line("x", 0, 10, 0.0, false), "x  0/10 (0%)  0/s  0.0 s");
}

}  // namespace
}  // namespace covernet
