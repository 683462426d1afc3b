#include "render/stroke_geometry.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tbv {
namespace {

TEST(DashIntervals, OneMetreOnOneMetreOffStretchedToFill) {
  // 3.5 m: floor(3.5) = 3 pieces of 3.5/3 m, pieces 0 and 2 drawn (the reference's
  // floor(L/50 px) + 1 resampled points, segments 0-1 and 2-3).
  const auto dashes = dash_intervals(3.5, 1.0, 1.0);
  ASSERT_EQ(dashes.size(), 2u);
  EXPECT_NEAR(dashes[0].start, 0.0, 1e-12);
  EXPECT_NEAR(dashes[0].end, 3.5 / 3, 1e-12);
  EXPECT_NEAR(dashes[1].start, 7.0 / 3, 1e-12);
  EXPECT_NEAR(dashes[1].end, 3.5, 1e-12);
  // 4.2 m: 4 pieces of 1.05 m, dashes 0 and 2; the pattern ends with a gap.
  const auto even = dash_intervals(4.2, 1.0, 1.0);
  ASSERT_EQ(even.size(), 2u);
  EXPECT_NEAR(even[1].start, 2.1, 1e-12);
  EXPECT_NEAR(even[1].end, 3.15, 1e-12);
}

TEST(DashIntervals, ShortLinesAndBadInputsDrawNothing) {
  EXPECT_TRUE(dash_intervals(0.99, 1.0, 1.0).empty());
  EXPECT_EQ(dash_intervals(1.0, 1.0, 1.0).size(), 1u);
  EXPECT_EQ(dash_intervals(3.0 - 1e-12, 1.0, 1.0).size(), 2u);  // rounding noise keeps the count
  EXPECT_TRUE(dash_intervals(5.0, 0.0, 1.0).empty());
  EXPECT_TRUE(dash_intervals(-1.0, 1.0, 1.0).empty());
  EXPECT_TRUE(dash_intervals(std::nan(""), 1.0, 1.0).empty());
}

TEST(DashIntervals, UnequalOnOffKeepsTheRatio) {
  // 1 m on / 2 m off over 7 m: floor(14 / 3) = 4 pieces (on, off, on, off) = 2 + 4 = 6 m nominal.
  const auto dashes = dash_intervals(7.0, 1.0, 2.0);
  ASSERT_EQ(dashes.size(), 2u);
  const double s = 7.0 / 6.0;
  EXPECT_NEAR(dashes[0].end, s, 1e-12);
  EXPECT_NEAR(dashes[1].start, 3.0 * s, 1e-12);
  EXPECT_NEAR(dashes[1].end, 4.0 * s, 1e-12);
}

TEST(DashPieces, FollowTheCurveAndTrimTheEnds) {
  // An L-shaped polyline 2 m + 2 m: 4 pieces, dash 0 = [0, 1], dash 1 = [2, 3] passes the corner.
  const Polyline2 line = {{0, 0}, {2, 0}, {2, 2}};
  const auto pieces = dash_pieces(line, 1.0, 1.0);
  ASSERT_EQ(pieces.size(), 2u);
  EXPECT_EQ(pieces[0], (Polyline2{{0, 0}, {1, 0}}));
  ASSERT_EQ(pieces[1].size(), 2u);
  EXPECT_TRUE(pieces[1][0].isApprox(Eigen::Vector2d(2, 0)));
  EXPECT_TRUE(pieces[1][1].isApprox(Eigen::Vector2d(2, 1)));
  const Polyline2 bent = {{0, 0}, {2.5, 0}, {2.5, 2}};
  const auto around = dash_pieces(bent, 1.0, 1.0);  // 4.5 m -> 4 pieces of 1.125 m
  ASSERT_EQ(around.size(), 2u);
  ASSERT_EQ(around[1].size(), 3u);  // the corner vertex is kept
  EXPECT_TRUE(around[1][1].isApprox(Eigen::Vector2d(2.5, 0)));
  const auto trimmed = dash_pieces(line, 1.0, 1.0, 0.06);
  EXPECT_TRUE(trimmed[0][0].isApprox(Eigen::Vector2d(0.06, 0)));
  EXPECT_TRUE(trimmed[0][1].isApprox(Eigen::Vector2d(0.94, 0)));
  const auto dots = dash_pieces(line, 1.0, 1.0, 0.7);  // trim longer than half a dash
  EXPECT_TRUE(dots[0][0].isApprox(Eigen::Vector2d(0.5, 0)));
  EXPECT_TRUE(dots[0][1].isApprox(Eigen::Vector2d(0.5, 0)));
}

TEST(CrosswalkRectangle, FitsOnTheShorterEdge) {
  // edge1: 4 m along x at y = 0; edge2: 6 m along x at y = 3, so A = edge1.
  const auto r = fit_crosswalk_rectangle({Eigen::Vector2d(0, 0), Eigen::Vector2d(4, 0)},
                                         {Eigen::Vector2d(-1, 3), Eigen::Vector2d(5, 3)});
  ASSERT_TRUE(r.has_value());
  EXPECT_TRUE(r->v0.isApprox(Eigen::Vector2d(0, 0)));
  EXPECT_TRUE(r->v1.isApprox(Eigen::Vector2d(4, 0)));
  EXPECT_NEAR(r->v2.x(), 0.0, 1e-9);
  EXPECT_NEAR(r->v2.y(), 3.0, 1e-9);
  EXPECT_TRUE(r->v3.isApprox(Eigen::Vector2d(4, 3)));
  EXPECT_DOUBLE_EQ(r->length(), 4.0);
  // B below A and beyond B's own end: the +90 degree ray misses, the opposite normal meets
  // B's 10 km extension.
  const auto below = fit_crosswalk_rectangle({Eigen::Vector2d(10, 2), Eigen::Vector2d(11, 2)},
                                             {Eigen::Vector2d(0, 0), Eigen::Vector2d(3, 0)});
  ASSERT_TRUE(below.has_value());
  EXPECT_TRUE(below->v0.isApprox(Eigen::Vector2d(10, 2)));  // A = the 1 m edge
  EXPECT_NEAR(below->v2.x(), 10.0, 1e-9);
  EXPECT_NEAR(below->v2.y(), 0.0, 1e-9);
  EXPECT_TRUE(below->v3.isApprox(Eigen::Vector2d(11, 0)));
}

TEST(CrosswalkRectangle, DegenerateEdgesDoNotFit) {
  EXPECT_FALSE(fit_crosswalk_rectangle({Eigen::Vector2d(1, 1), Eigen::Vector2d(1, 1)},
                                       {Eigen::Vector2d(0, 3), Eigen::Vector2d(4, 3)}));
  // B along A's normal through v0's line: the ray runs parallel to B and never crosses it.
  EXPECT_FALSE(fit_crosswalk_rectangle({Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0)},
                                       {Eigen::Vector2d(5, 0), Eigen::Vector2d(5, 3)}));
}

TEST(CrosswalkStripes, CountIsCeilTwoLMinusOneGrayFirst) {
  for (const double length : {4.0, 4.3, 2.6, 9.99}) {
    CrosswalkRectangle r;
    r.v1 = {length, 0};
    r.v2 = {0, 3};
    r.v3 = {length, 3};
    const auto stripes = crosswalk_stripes(r, 0.5);
    const auto expected = static_cast<std::size_t>(std::ceil(2.0 * length)) - 1;
    ASSERT_EQ(stripes.size(), expected) << length;
    EXPECT_FALSE(stripes[0].white);
    EXPECT_TRUE(stripes[1].white);
    EXPECT_TRUE(stripes[0].corners[0].isApprox(Eigen::Vector2d(0, 0)));
    const double step = length / static_cast<double>(expected);
    EXPECT_NEAR(stripes[0].corners[1].x(), step, 1e-9);
    EXPECT_NEAR(stripes[0].corners[2].y(), 3.0, 1e-9);
    EXPECT_TRUE(stripes.back().corners[1].isApprox(r.v1));
  }
  CrosswalkRectangle tiny;
  tiny.v1 = {0.4, 0};
  EXPECT_TRUE(crosswalk_stripes(tiny, 0.5).empty());
}

}  // namespace
}  // namespace tbv
