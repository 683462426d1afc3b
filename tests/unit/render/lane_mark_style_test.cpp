#include "render/lane_mark_style.h"

#include <gtest/gtest.h>

namespace tbv {
namespace {

using T = LaneMarkType;
constexpr auto kSolid = StrokePattern::Solid;
constexpr auto kDashed = StrokePattern::Dashed;

TEST(LaneMarkStyle, ColoursFollowThePalette) {
  EXPECT_EQ(bev_mark_colour(T::SolidWhite), (Rgb{255, 255, 255}));
  EXPECT_EQ(bev_mark_colour(T::DashSolidWhite), (Rgb{255, 255, 255}));
  EXPECT_EQ(bev_mark_colour(T::DoubleDashYellow), (Rgb{250, 210, 1}));
  EXPECT_EQ(bev_mark_colour(T::SolidDashYellow), (Rgb{250, 210, 1}));
  EXPECT_EQ(bev_mark_colour(T::None), (Rgb{255, 0, 0}));
  EXPECT_EQ(bev_mark_colour(T::Unknown), (Rgb{255, 0, 0}));
  EXPECT_EQ(bev_mark_colour(T::SolidBlue), (Rgb{255, 0, 0}));  // as the reference BEV
}

TEST(LaneMarkStyle, SingleMarksHaveOneStrokeOnTheBoundary) {
  for (const T type : {T::SolidWhite, T::SolidYellow, T::SolidBlue, T::None, T::Unknown}) {
    for (const BoundarySide side : {BoundarySide::Left, BoundarySide::Right})
      EXPECT_EQ(mark_strokes(type, side), (std::vector<MarkStroke>{{kSolid, 0}})) << to_string(type);
  }
  for (const T type : {T::DashedWhite, T::DashedYellow})
    EXPECT_EQ(mark_strokes(type, BoundarySide::Left), (std::vector<MarkStroke>{{kDashed, 0}}));
}

TEST(LaneMarkStyle, DoubleMarksHaveTwoOffsetStrokes) {
  for (const T type : {T::DoubleSolidWhite, T::DoubleSolidYellow})
    EXPECT_EQ(mark_strokes(type, BoundarySide::Right), (std::vector<MarkStroke>{{kSolid, +1}, {kSolid, -1}}));
  for (const T type : {T::DoubleDashWhite, T::DoubleDashYellow})
    EXPECT_EQ(mark_strokes(type, BoundarySide::Left),
              (std::vector<MarkStroke>{{kDashed, +1}, {kDashed, -1}}));
}

TEST(LaneMarkStyle, MixedMarksPutTheFirstNamedPatternOnTheLaneSide) {
  // docs/method.md §5.5: SOLID_DASH on a right boundary: left offset solid, right offset dashed.
  const std::vector<MarkStroke> left_solid = {{kSolid, +1}, {kDashed, -1}};
  const std::vector<MarkStroke> left_dashed = {{kDashed, +1}, {kSolid, -1}};
  EXPECT_EQ(mark_strokes(T::SolidDashWhite, BoundarySide::Right), left_solid);
  EXPECT_EQ(mark_strokes(T::SolidDashYellow, BoundarySide::Right), left_solid);
  EXPECT_EQ(mark_strokes(T::DashSolidYellow, BoundarySide::Left), left_solid);
  EXPECT_EQ(mark_strokes(T::SolidDashWhite, BoundarySide::Left), left_dashed);
  EXPECT_EQ(mark_strokes(T::SolidDashYellow, BoundarySide::Left), left_dashed);
  EXPECT_EQ(mark_strokes(T::DashSolidYellow, BoundarySide::Right), left_dashed);
  // DASH_SOLID_WHITE (the reference raises) mirrors SOLID_DASH_WHITE like its yellow twin.
  EXPECT_EQ(mark_strokes(T::DashSolidWhite, BoundarySide::Left), left_solid);
  EXPECT_EQ(mark_strokes(T::DashSolidWhite, BoundarySide::Right), left_dashed);
}

TEST(LaneMarkStyle, EveryTypeHasAStyle) {
  for (const T type : kAllLaneMarkTypes) {
    for (const BoundarySide side : {BoundarySide::Left, BoundarySide::Right}) {
      const auto strokes = mark_strokes(type, side);
      EXPECT_EQ(strokes.size(), is_double(type) ? 2u : 1u) << to_string(type);
    }
  }
}

}  // namespace
}  // namespace tbv
