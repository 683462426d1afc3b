#include "geometry/polyline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace tbv {
namespace {

using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

TEST(PolylineLength, SumsSegmentsIn2dAnd3d) {
  EXPECT_DOUBLE_EQ(polyline_length(Polyline2{V2(0, 0), V2(3, 4), V2(3, 10)}), 11.0);
  EXPECT_DOUBLE_EQ(polyline_length(Polyline3{V3(0, 0, 0), V3(1, 2, 2)}), 3.0);
  EXPECT_DOUBLE_EQ(polyline_length(Polyline2{V2(1, 1)}), 0.0);
  EXPECT_DOUBLE_EQ(polyline_length(Polyline2{}), 0.0);
  const auto cumulative = cumulative_lengths(Polyline2{V2(0, 0), V2(3, 4), V2(3, 10)});
  ASSERT_EQ(cumulative.size(), 3u);
  EXPECT_DOUBLE_EQ(cumulative[1], 5.0);
  EXPECT_DOUBLE_EQ(cumulative[2], 11.0);
}

TEST(ResampleByArcLength, EvenlySpacedAlongAnLShape) {
  // Length 20: 10 along x, then 10 along y. 5 points -> every 5 m.
  const Polyline2 l_shape{V2(0, 0), V2(10, 0), V2(10, 10)};
  const Polyline2 out = resample_by_arc_length(l_shape, 5);
  ASSERT_EQ(out.size(), 5u);
  EXPECT_TRUE(out[0].isApprox(V2(0, 0)));
  EXPECT_TRUE(out[1].isApprox(V2(5, 0)));
  EXPECT_TRUE(out[2].isApprox(V2(10, 0)));
  EXPECT_TRUE(out[3].isApprox(V2(10, 5)));
  EXPECT_EQ(out[4], V2(10, 10));  // the end is exact
}

TEST(ResampleByArcLength, DuplicatePointsAreSteppedOver) {
  const Polyline2 with_duplicate{V2(0, 0), V2(0, 0), V2(4, 0), V2(4, 0), V2(8, 0)};
  const Polyline2 out = resample_by_arc_length(with_duplicate, 3);
  ASSERT_EQ(out.size(), 3u);
  EXPECT_TRUE(out[1].isApprox(V2(4, 0)));
  for (const auto& p : resample_by_arc_length(with_duplicate, 9)) EXPECT_TRUE(p.allFinite());
}

TEST(ResampleByArcLength, ThreeDimensionalUsesThreeDimensionalLength) {
  const Polyline3 ramp{V3(0, 0, 0), V3(3, 0, 4), V3(3, 0, 14)};  // 5 + 10
  const Polyline3 out = resample_by_arc_length(ramp, 4);         // every 5 m
  ASSERT_EQ(out.size(), 4u);
  EXPECT_TRUE(out[1].isApprox(V3(3, 0, 4)));
  EXPECT_TRUE(out[2].isApprox(V3(3, 0, 9)));
}

TEST(ResampleByArcLength, DegenerateInputs) {
  EXPECT_TRUE(resample_by_arc_length(Polyline2{}, 5).empty());
  EXPECT_TRUE(resample_by_arc_length(Polyline2{V2(1, 2), V2(3, 4)}, 0).empty());
  const Polyline2 single = resample_by_arc_length(Polyline2{V2(1, 2)}, 3);
  ASSERT_EQ(single.size(), 3u);
  EXPECT_EQ(single[2], V2(1, 2));
  const Polyline2 one = resample_by_arc_length(Polyline2{V2(1, 2), V2(5, 2)}, 1);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], V2(1, 2));
}

TEST(PointAtArcLength, ClampsAndInterpolates) {
  const Polyline2 line{V2(0, 0), V2(10, 0), V2(10, 10)};
  EXPECT_TRUE(point_at_arc_length(line, 12.5).isApprox(V2(10, 2.5)));
  EXPECT_EQ(point_at_arc_length(line, -1.0), V2(0, 0));
  EXPECT_EQ(point_at_arc_length(line, 99.0), V2(10, 10));
}

TEST(Distances, PointToPolylineAndRing) {
  const Polyline2 open{V2(0, 0), V2(10, 0), V2(10, 10)};
  EXPECT_DOUBLE_EQ(point_to_polyline_distance(V2(5, 3), open), 3.0);
  EXPECT_DOUBLE_EQ(point_to_polyline_distance(V2(-3, -4), open), 5.0);  // nearest: the end point
  // Near the closing edge (10,10)->(0,0) only the ring distance sees it.
  EXPECT_NEAR(point_to_ring_distance(V2(4, 6), open), std::sqrt(2.0), 1e-12);
  EXPECT_DOUBLE_EQ(point_to_polyline_distance(V2(4, 6), open), 6.0);
  EXPECT_EQ(point_to_polyline_distance(V2(0, 0), Polyline2{}), std::numeric_limits<double>::infinity());
  EXPECT_DOUBLE_EQ(point_to_segment_distance(V2(3, 4), V2(0, 0), V2(0, 0)), 5.0);
}

TEST(Linf, DistanceAndStrictNearbyTest) {
  EXPECT_DOUBLE_EQ(linf_distance(V2(0, 0), V2(-3, 2)), 3.0);
  // A long segment whose end points are both 30 m away but whose middle passes 0 m from the centre.
  const Polyline2 long_segment{V2(-30, 0), V2(30, 0)};
  EXPECT_TRUE(any_sample_within_linf(long_segment, V2(0, 0), 20.0));
  EXPECT_FALSE(any_sample_within_linf(long_segment, V2(0, 21), 20.0));
  // Strict: a sample exactly at distance 20 does not count.
  EXPECT_FALSE(any_sample_within_linf(Polyline2{V2(20, 0), V2(20, 5)}, V2(0, 0), 20.0));
  EXPECT_TRUE(any_sample_within_linf(Polyline2{V2(19.999, 0), V2(20, 5)}, V2(0, 0), 20.0));
  // 3-D: z is ignored.
  EXPECT_TRUE(any_sample_within_linf(Polyline3{V3(1, 1, 500), V3(2, 2, 500)}, V2(0, 0), 5.0));
  // Only samples count, not the continuous line: 2 samples of a segment through the centre.
  EXPECT_FALSE(any_sample_within_linf(Polyline2{V2(-10, 0), V2(10, 0)}, V2(0, 0), 5.0, 2));
}

TEST(Linf, NearbyTestAgreesWithExplicitSamples) {
  const Polyline2 wiggle{V2(0, 0), V2(3, 1), V2(3, 1), V2(4, 7), V2(-2, 9), V2(-2.5, 9.1), V2(6, 12)};
  Polyline3 wiggle3;
  for (const auto& p : wiggle) wiggle3.emplace_back(p.x(), p.y(), 100.0 * p.x());
  for (double cx = -4; cx <= 8; cx += 0.37) {
    for (double radius : {0.05, 0.3, 1.1, 2.5}) {
      const V2 centre(cx, 0.61 * cx + 3.0);
      bool expected = false;
      for (const auto& s : resample_by_arc_length(wiggle, 50))
        expected = expected || linf_distance(s, centre) < radius;
      ASSERT_EQ(any_sample_within_linf(wiggle, centre, radius), expected) << cx << " " << radius;
      ASSERT_EQ(any_sample_within_linf(wiggle3, centre, radius), expected) << cx << " " << radius;
    }
  }
}

TEST(Normals, FiniteDifferenceTangentsAndLeftNormals) {
  const Polyline2 corner{V2(0, 0), V2(10, 0), V2(10, 10)};
  const auto tangents = vertex_tangents(corner);
  EXPECT_TRUE(tangents[0].isApprox(V2(1, 0)));
  EXPECT_TRUE(tangents[1].isApprox(V2(1, 1).normalized()));  // central difference p2 - p0
  EXPECT_TRUE(tangents[2].isApprox(V2(0, 1)));
  const auto normals = vertex_normals(corner);
  EXPECT_TRUE(normals[0].isApprox(V2(0, 1)));  // left of +x is +y
  EXPECT_TRUE(normals[2].isApprox(V2(-1, 0)));
  EXPECT_EQ(vertex_tangents(Polyline2{V2(1, 1), V2(1, 1)})[0], V2(0, 0));
}

TEST(OffsetPolyline, ShiftsAlongLeftNormalAndKeepsZ) {
  const Polyline2 straight{V2(0, 0), V2(5, 0), V2(10, 0)};
  const Polyline2 left = offset_polyline(straight, 0.152);
  const Polyline2 right = offset_polyline(straight, -0.152);
  for (std::size_t i = 0; i < 3; ++i) {
    EXPECT_NEAR(left[i].y(), 0.152, 1e-12);
    EXPECT_NEAR(right[i].y(), -0.152, 1e-12);
    EXPECT_DOUBLE_EQ(left[i].x(), straight[i].x());
  }
  const Polyline3 in3{V3(0, 0, 7), V3(0, 4, 8)};  // heading +y: left is -x
  const Polyline3 out3 = offset_polyline(in3, 1.0);
  EXPECT_TRUE(out3[0].isApprox(V3(-1, 0, 7)));
  EXPECT_TRUE(out3[1].isApprox(V3(-1, 4, 8)));
}

TEST(Densify, SplitsLongSegmentsKeepingVertices) {
  const Polyline2 out = densify(Polyline2{V2(0, 0), V2(10, 0), V2(10, 1)}, 4.0);
  // 10 m -> 3 parts of 3.333 m; 1 m -> 1 part.
  ASSERT_EQ(out.size(), 5u);
  EXPECT_TRUE(out[1].isApprox(V2(10.0 / 3.0, 0)));
  EXPECT_EQ(out[3], V2(10, 0));
  EXPECT_EQ(out[4], V2(10, 1));
  const Polyline3 out3 = densify(Polyline3{V3(0, 0, 0), V3(0, 0, 2)}, 1.0);
  ASSERT_EQ(out3.size(), 3u);
  EXPECT_TRUE(out3[1].isApprox(V3(0, 0, 1)));
  EXPECT_EQ(densify(Polyline2{V2(0, 0), V2(1, 0)}, 0.0).size(), 2u);
}

}  // namespace
}  // namespace tbv
