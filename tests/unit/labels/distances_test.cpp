// Event distances under both rules, on geometry with known answers (docs/method.md §9.2).
#include "labels/distances.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace tbv {
namespace {

ChangeEvent square_crosswalk() {
  ChangeEvent e;
  e.world_type = WorldChangeType::insert_crosswalk;
  e.map_class = map_side_class(e.world_type);
  e.polygon = {{0, 0}, {10, 0}, {10, 10}, {0, 10}};
  e.has_geometry = true;
  return e;
}

ChangeEvent lane(const Polyline2& points) {
  ChangeEvent e;
  e.world_type = WorldChangeType::lane_geometry_change;
  e.map_class = map_side_class(e.world_type);
  for (const auto& p : points) e.endpoints.push_back({p, "middle", GpsKeySpelling::missing});
  e.has_geometry = points.size() >= 2;
  return e;
}

TEST(LinfDistance, SegmentCasesWithKnownAnswers) {
  // Vertical segment through x = 1: the closest point is (1, 0).
  EXPECT_DOUBLE_EQ(linf_point_to_segment_distance({0, 0}, {1, -5}, {1, 5}), 1.0);
  // Anti-diagonal x + y = 10: minimum of max(|x|, |y|) is at (5, 5).
  EXPECT_DOUBLE_EQ(linf_point_to_segment_distance({0, 0}, {10, 0}, {0, 10}), 5.0);
  // Beyond the end: the end point.
  EXPECT_DOUBLE_EQ(linf_point_to_segment_distance({0, 0}, {3, 4}, {3, 40}), 4.0);
  // Degenerate segment.
  EXPECT_DOUBLE_EQ(linf_point_to_segment_distance({0, 0}, {-2, 7}, {-2, 7}), 7.0);
  EXPECT_EQ(linf_point_to_polyline_distance({0, 0}, {}), std::numeric_limits<double>::infinity());
}

TEST(LinfDistance, MatchesDenseSamplingOnAwkwardSegments) {
  const Eigen::Vector2d p(0.3, -1.7);
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> segments = {
      {{-4, 3}, {6, -2}}, {{2, 2}, {2.5, -9}}, {{-7, -7}, {8, 1}}, {{5, 5}, {-5, 6}}};
  for (const auto& [a, b] : segments) {
    double sampled = std::numeric_limits<double>::infinity();
    for (int i = 0; i <= 200000; ++i)
      sampled = std::min(sampled, linf_distance(p, a + (b - a) * (i / 200000.0)));
    EXPECT_NEAR(linf_point_to_segment_distance(p, a, b), sampled, 1e-4);
    EXPECT_LE(linf_point_to_segment_distance(p, a, b), sampled + 1e-12);
  }
}

TEST(EventDistances, InsideASquareCrosswalkTheReferenceUsesTheRing) {
  const EventDistances d = event_distances(square_crosswalk(), {3, 5});
  EXPECT_DOUBLE_EQ(d.euclidean_m, 3.0);         // nearest edge x = 0
  EXPECT_DOUBLE_EQ(d.euclidean_region_m, 0.0);  // paper-consistent: inside
  EXPECT_DOUBLE_EQ(d.linf_m, 0.0);
}

TEST(EventDistances, TwentyFiveMetresOffOnTheDiagonalIsOutUnderBothRules) {
  const EventDistances d = event_distances(square_crosswalk(), {35, 35});
  EXPECT_DOUBLE_EQ(d.euclidean_m, 25.0 * std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(d.euclidean_region_m, 25.0 * std::sqrt(2.0));
  EXPECT_DOUBLE_EQ(d.linf_m, 25.0);
}

TEST(EventDistances, LaneCornerAtFifteenFifteenSplitsTheRules) {
  // An L-shaped polyline with its corner at the origin, the ego at (15, 15).
  const EventDistances d = event_distances(lane({{-10, 0}, {0, 0}, {0, -10}}), {15, 15});
  EXPECT_NEAR(d.euclidean_m, 21.2132034, 1e-6);  // >= 20: out for the reference
  EXPECT_DOUBLE_EQ(d.euclidean_region_m, d.euclidean_m);
  EXPECT_DOUBLE_EQ(d.linf_m, 15.0);  // < 20: in for the paper
}

TEST(EventDistances, NoGeometryIsInfinitelyFar) {
  const EventDistances d = event_distances(lane({{1, 1}}), {1, 1});
  EXPECT_EQ(d.euclidean_m, std::numeric_limits<double>::infinity());
  EXPECT_EQ(d.linf_m, std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace tbv
