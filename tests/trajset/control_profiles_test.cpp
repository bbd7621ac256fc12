#include "covernet/trajset/control_profiles.hpp"

#include <gtest/gtest.h>

namespace covernet::trajset {
namespace {

TEST(ControlProfiles, DefaultGridAndOrder) {
  const ControlGridOptions grid;
  EXPECT_EQ(grid.lateral_accel_mps2.values().size(), 33u);       // -4 .. 4 by 0.25
  EXPECT_EQ(grid.longitudinal_accel_mps2.values().size(), 29u);  // -4 .. 3 by 0.25
  const auto profiles = make_control_profiles(grid);
  ASSERT_EQ(profiles.size(), 33u * 29u);
  EXPECT_EQ(profiles[0].segments.size(), 1u);
  EXPECT_EQ(profiles[0].segments[0].steer, -4.0);
  EXPECT_EQ(profiles[0].segments[0].accel_mps2, -4.0);
  EXPECT_EQ(profiles[1].segments[0].accel_mps2, -3.75);  // longitudinal fastest
  EXPECT_EQ(profiles[29].segments[0].steer, -3.75);
  EXPECT_EQ(profiles[16 * 29 + 16].segments[0].steer, 0.0);  // exactly 0, no drift
  EXPECT_EQ(profiles[16 * 29 + 16].segments[0].accel_mps2, 0.0);
  EXPECT_EQ(profiles.back().segments[0].steer, 4.0);
  EXPECT_EQ(profiles.back().segments[0].accel_mps2, 3.0);
}

TEST(ControlProfiles, PiecewiseGridOverANonUniformHorizon) {
  ControlGridOptions grid;
  grid.lateral_accel_mps2 = {-1.0, 1.0, 1.0};
  grid.longitudinal_accel_mps2 = {0.0, 1.0, 1.0};
  grid.segment_ends_s = {2.0, 6.0};
  const auto profiles = make_control_profiles(grid);
  ASSERT_EQ(profiles.size(), 36u);  // (3 x 2)^2
  EXPECT_EQ(profiles[1].segments[0].steer, -1.0);
  EXPECT_EQ(profiles[1].segments[1].accel_mps2, 1.0);  // the last segment varies fastest
  EXPECT_EQ(profiles[6].segments[0].accel_mps2, 1.0);
  EXPECT_EQ(profiles[6].segments[1].accel_mps2, 0.0);
  EXPECT_EQ(profiles[35].segments[0].until_s, 2.0);
  EXPECT_EQ(profiles[35].segments[1].until_s, 6.0);
  EXPECT_EQ(profiles[35].validate(), "");
}

TEST(ControlProfiles, ParsesGridSpecs) {
  ControlGridOptions grid;
  EXPECT_EQ(parse_control_grid("lat=-2:2:1,lon=-1:1:0.5", grid), "");
  EXPECT_EQ(grid.lateral_accel_mps2.values(), (std::vector<double>{-2, -1, 0, 1, 2}));
  EXPECT_EQ(grid.longitudinal_accel_mps2.values(), (std::vector<double>{-1, -0.5, 0, 0.5, 1}));
  EXPECT_EQ(parse_control_grid("lon=0:2:1", grid), "");  // lateral left as it was
  EXPECT_EQ(grid.lateral_accel_mps2.values().size(), 5u);
  const ControlGridOptions before = grid;
  EXPECT_NE(parse_control_grid("lat=1:2", grid), "");
  EXPECT_NE(parse_control_grid("steer=0:1:1", grid), "");
  EXPECT_NE(parse_control_grid("lat=0:1:0", grid).find("step"), std::string::npos);
  EXPECT_NE(parse_control_grid("lat=2:1:1", grid).find("below"), std::string::npos);
  EXPECT_NE(parse_control_grid("lat=a:1:1", grid), "");
  EXPECT_EQ(grid.lateral_accel_mps2.values(), before.lateral_accel_mps2.values());  // untouched
}

}  // namespace
}  // namespace covernet::trajset
