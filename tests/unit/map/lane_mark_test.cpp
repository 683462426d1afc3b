#include "map/lane_mark.h"

#include <gtest/gtest.h>

#include <set>
#include <string>

namespace tbv {
namespace {

TEST(LaneMarkType, AllFifteenRoundTripThroughTheirJsonNames) {
  std::set<std::string> names;
  for (LaneMarkType type : kAllLaneMarkTypes) {
    const std::string_view name = to_string(type);
    names.insert(std::string(name));
    ASSERT_EQ(parse_lane_mark_type(name), type) << name;
  }
  EXPECT_EQ(names.size(), 15u);
  EXPECT_EQ(to_string(LaneMarkType::DashSolidYellow), "DASH_SOLID_YELLOW");
  EXPECT_EQ(to_string(LaneMarkType::DoubleDashWhite), "DOUBLE_DASH_WHITE");
  EXPECT_EQ(to_string(LaneMarkType::SolidBlue), "SOLID_BLUE");
  EXPECT_EQ(to_string(LaneMarkType::None), "NONE");
  EXPECT_EQ(to_string(LaneMarkType::Unknown), "UNKNOWN");
  EXPECT_FALSE(parse_lane_mark_type("FOO").has_value());
  EXPECT_FALSE(parse_lane_mark_type("dashed_white").has_value());  // case matters
  EXPECT_FALSE(parse_lane_mark_type("").has_value());
}

TEST(LaneMarkType, ColourPaintAndDoubleness) {
  EXPECT_EQ(mark_color(LaneMarkType::DashedWhite), MarkColor::White);
  EXPECT_EQ(mark_color(LaneMarkType::DashSolidYellow), MarkColor::Yellow);
  EXPECT_EQ(mark_color(LaneMarkType::SolidBlue), MarkColor::Blue);
  EXPECT_EQ(mark_color(LaneMarkType::None), MarkColor::Implicit);
  EXPECT_EQ(mark_color(LaneMarkType::Unknown), MarkColor::Implicit);
  EXPECT_TRUE(is_painted(LaneMarkType::SolidBlue));
  EXPECT_FALSE(is_painted(LaneMarkType::None));
  int doubles = 0;
  for (LaneMarkType type : kAllLaneMarkTypes) doubles += is_double(type) ? 1 : 0;
  EXPECT_EQ(doubles, 8);  // DOUBLE_* (4), SOLID_DASH_* (2), DASH_SOLID_* (2)
  EXPECT_TRUE(is_double(LaneMarkType::SolidDashWhite));
  EXPECT_FALSE(is_double(LaneMarkType::DashedYellow));
}

TEST(LaneType, ThreeTypes) {
  EXPECT_EQ(parse_lane_type("VEHICLE"), LaneType::Vehicle);
  EXPECT_EQ(parse_lane_type("BIKE"), LaneType::Bike);
  EXPECT_EQ(parse_lane_type("BUS"), LaneType::Bus);
  EXPECT_FALSE(parse_lane_type("TRAM").has_value());
  EXPECT_EQ(to_string(LaneType::Bus), "BUS");
}

}  // namespace
}  // namespace tbv
