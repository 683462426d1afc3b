#include "geometry/polygon.h"

#include <gtest/gtest.h>

#include <cmath>

namespace tbv {
namespace {

using V2 = Eigen::Vector2d;

Polyline2 square(double x0, double y0, double side) {
  return {V2(x0, y0), V2(x0 + side, y0), V2(x0 + side, y0 + side), V2(x0, y0 + side)};
}

TEST(PolygonArea, SignedByOrientationOpenOrClosed) {
  Polyline2 ccw = square(0, 0, 2);
  EXPECT_DOUBLE_EQ(signed_area(ccw), 4.0);
  Polyline2 closed = ccw;
  closed.push_back(ccw.front());
  EXPECT_DOUBLE_EQ(signed_area(closed), 4.0);
  Polyline2 cw(ccw.rbegin(), ccw.rend());
  EXPECT_DOUBLE_EQ(signed_area(cw), -4.0);
  EXPECT_DOUBLE_EQ(polygon_area(cw), 4.0);
  EXPECT_DOUBLE_EQ(signed_area(Polyline2{V2(0, 0), V2(1, 1)}), 0.0);
}

TEST(PointInPolygon, ConcaveRing) {
  // A "U": the notch (1..2, 1..3) is outside.
  const Polyline2 u{V2(0, 0), V2(3, 0), V2(3, 3), V2(2, 3), V2(2, 1), V2(1, 1), V2(1, 3), V2(0, 3)};
  EXPECT_TRUE(point_in_polygon(V2(0.5, 2.5), u));
  EXPECT_TRUE(point_in_polygon(V2(1.5, 0.5), u));
  EXPECT_FALSE(point_in_polygon(V2(1.5, 2.0), u));
  EXPECT_FALSE(point_in_polygon(V2(4.0, 1.0), u));
  EXPECT_FALSE(point_in_polygon(V2(0, 0), Polyline2{}));
}

TEST(ConvexHull, CounterClockwiseWithoutInteriorOrCollinearPoints) {
  const Polyline2 hull = convex_hull({V2(0, 0), V2(2, 0), V2(1, 0), V2(2, 2), V2(0, 2), V2(1, 1), V2(2, 2)});
  ASSERT_EQ(hull.size(), 4u);
  EXPECT_DOUBLE_EQ(signed_area(hull), 4.0);
  EXPECT_EQ(hull[0], V2(0, 0));  // starts at the lowest-leftmost point
  EXPECT_EQ(convex_hull({V2(1, 1), V2(1, 1)}).size(), 1u);
}

TEST(ClipByConvex, OverlapOfTwoSquares) {
  const Polyline2 clipped = clip_by_convex(square(0, 0, 2), square(1, 1, 2));
  EXPECT_DOUBLE_EQ(polygon_area(clipped), 1.0);
  // Clockwise clip windows work too.
  Polyline2 cw = square(1, 1, 2);
  std::reverse(cw.begin(), cw.end());
  EXPECT_DOUBLE_EQ(convex_intersection_area(square(0, 0, 2), cw), 1.0);
  EXPECT_TRUE(clip_by_convex(square(0, 0, 1), square(5, 5, 1)).empty());
}

TEST(ConvexIou, CrosswalkLikeRectangles) {
  EXPECT_DOUBLE_EQ(convex_iou(square(0, 0, 2), square(0, 0, 2)), 1.0);
  EXPECT_DOUBLE_EQ(convex_iou(square(0, 0, 2), square(1, 1, 2)), 1.0 / 7.0);
  EXPECT_DOUBLE_EQ(convex_iou(square(0, 0, 2), square(3, 0, 2)), 0.0);
  // A 45-degree rotated unit-area diamond centred in a 2x2 square: IoU = 2 / 4.
  const Polyline2 diamond{V2(1, 0), V2(2, 1), V2(1, 2), V2(0, 1)};
  EXPECT_NEAR(convex_iou(square(0, 0, 2), diamond), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(convex_iou(Polyline2{}, Polyline2{}), 0.0);
}

TEST(SegmentIntersection, CrossingTouchingParallel) {
  const auto x = segment_intersection(V2(0, 0), V2(2, 2), V2(0, 2), V2(2, 0));
  ASSERT_TRUE(x.has_value());
  EXPECT_TRUE(x->point.isApprox(V2(1, 1)));
  EXPECT_DOUBLE_EQ(x->t, 0.5);
  EXPECT_DOUBLE_EQ(x->u, 0.5);
  const auto touch = segment_intersection(V2(0, 0), V2(1, 0), V2(1, -1), V2(1, 1));
  ASSERT_TRUE(touch.has_value());
  EXPECT_DOUBLE_EQ(touch->t, 1.0);
  EXPECT_FALSE(segment_intersection(V2(0, 0), V2(1, 0), V2(0, 1), V2(1, 1)).has_value());   // parallel
  EXPECT_FALSE(segment_intersection(V2(0, 0), V2(1, 0), V2(2, -1), V2(2, 1)).has_value());  // misses
  EXPECT_FALSE(segment_intersection(V2(0, 0), V2(2, 0), V2(1, 0), V2(3, 0)).has_value());   // collinear
}

TEST(IntervalsInside, UnionOfOverlappingAndSeparatePolygons) {
  // Along the x axis: [0,2] and [1,3] overlap -> [0,3]; [5,6] separate; [6,7] touches -> [5,7].
  const auto band = [](double x0, double x1) {
    return Polyline2{V2(x0, -1), V2(x1, -1), V2(x1, 1), V2(x0, 1)};
  };
  const std::vector<Polyline2> polygons{band(0, 2), band(1, 3), band(6, 7), band(5, 6)};
  const auto intervals = intervals_inside(polygons, V2(0, 0), V2(1, 0));
  ASSERT_EQ(intervals.size(), 2u);
  EXPECT_EQ(intervals[0], (LineInterval{0.0, 3.0}));
  EXPECT_EQ(intervals[1], (LineInterval{5.0, 7.0}));
}

TEST(IntervalsInside, ParameterScalesWithDirectionAndOrigin) {
  const auto intervals = intervals_inside({square(0, 0, 4)}, V2(2, 2), V2(0, -2));
  ASSERT_EQ(intervals.size(), 1u);
  EXPECT_DOUBLE_EQ(intervals[0].t0, -1.0);
  EXPECT_DOUBLE_EQ(intervals[0].t1, 1.0);
}

TEST(IntervalsInside, ConcavePolygonGivesTwoPieces) {
  const Polyline2 u{V2(0, 0), V2(3, 0), V2(3, 3), V2(2, 3), V2(2, 1), V2(1, 1), V2(1, 3), V2(0, 3)};
  Polyline2 closed = u;
  closed.push_back(u.front());  // closed rings behave the same
  for (const auto& ring : {u, closed}) {
    const auto intervals = intervals_inside({ring}, V2(-1, 2), V2(1, 0));
    ASSERT_EQ(intervals.size(), 2u);
    EXPECT_DOUBLE_EQ(intervals[0].t0, 1.0);
    EXPECT_DOUBLE_EQ(intervals[0].t1, 2.0);
    EXPECT_DOUBLE_EQ(intervals[1].t0, 3.0);
    EXPECT_DOUBLE_EQ(intervals[1].t1, 4.0);
  }
}

TEST(IntervalsInside, LineThroughVerticesAndAlongEdges) {
  // Through two opposite vertices of a diamond: one interval, not a broken pairing.
  const Polyline2 diamond{V2(1, 0), V2(2, 1), V2(1, 2), V2(0, 1)};
  const auto through = intervals_inside({diamond}, V2(-1, 1), V2(1, 0));
  ASSERT_EQ(through.size(), 1u);
  EXPECT_DOUBLE_EQ(through[0].t0, 1.0);
  EXPECT_DOUBLE_EQ(through[0].t1, 3.0);
  // Touching only the top vertex: nothing inside.
  EXPECT_TRUE(intervals_inside({diamond}, V2(0, 2), V2(1, 0)).empty());
  // Along the bottom edge of a square: no interval of positive length beyond the edge itself.
  const auto along = intervals_inside({square(0, 0, 1)}, V2(-1, 0), V2(1, 0));
  for (const auto& piece : along) {
    EXPECT_GE(piece.t0, 1.0);
    EXPECT_LE(piece.t1, 2.0);
  }
  EXPECT_TRUE(intervals_inside({square(0, 0, 1)}, V2(0, 0), V2(0, 0)).empty());
}

}  // namespace
}  // namespace tbv
