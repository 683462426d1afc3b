#pragma once
// A hand-made map for the perturbation tests: a straight road along +x, three segments long
// (x in [-45, 45]), with two lanes heading +x and one lane heading -x:
//   y in [3.5, 7]   lanes 33 -> 32 -> 31, heading -x (left boundary y = 3.5, right y = 7)
//   y in [0, 3.5]   lanes 11 -> 12 -> 13, heading +x
//   y in [-3.5, 0]  lanes 21 -> 22 -> 23, heading +x (the rightmost lanes)
// Marks: the centre line (y = 3.5) DOUBLE_SOLID_YELLOW on both sides, the lane divider (y = 0)
// DASHED_WHITE, the road edges SOLID_WHITE. One crosswalk (id 100) across the whole road at
// x in [5, 8]. The ego stands at the origin.
#include "map/vector_map.h"

namespace tbv::testing {

inline Polyline3 line_x(double x0, double x1, double y, int n = 7) {
  Polyline3 out;
  for (int i = 0; i < n; ++i) out.emplace_back(x0 + (x1 - x0) * i / (n - 1), y, 0.0);
  return out;
}

inline LaneSegment road_lane(std::int64_t id, double x0, double x1, double y_right, double y_left) {
  LaneSegment lane;
  lane.id = id;
  lane.right_boundary = line_x(x0, x1, y_right);
  lane.left_boundary = line_x(x0, x1, y_left);
  return lane;
}

inline VectorMap synthetic_road() {
  VectorMap map;
  const double xs[4] = {-45.0, -15.0, 15.0, 45.0};
  for (int s = 0; s < 3; ++s) {
    LaneSegment left = road_lane(11 + s, xs[s], xs[s + 1], 0.0, 3.5);
    left.left_mark = LaneMarkType::DoubleSolidYellow;
    left.right_mark = LaneMarkType::DashedWhite;
    left.right_neighbor = 21 + s;
    left.left_neighbor = 31 + s;
    if (s < 2) left.successors = {12 + s};
    LaneSegment right = road_lane(21 + s, xs[s], xs[s + 1], -3.5, 0.0);
    right.left_mark = LaneMarkType::DashedWhite;
    right.right_mark = LaneMarkType::SolidWhite;
    right.left_neighbor = 11 + s;
    if (s < 2) right.successors = {22 + s};
    // Heading -x: from x = xs[s+1] to xs[s]; its left is -y (the centre line at 3.5).
    LaneSegment back = road_lane(31 + s, xs[s + 1], xs[s], 7.0, 3.5);
    back.left_mark = LaneMarkType::DoubleSolidYellow;
    back.right_mark = LaneMarkType::SolidWhite;
    back.left_neighbor = 11 + s;
    if (s > 0) back.successors = {30 + s};
    map.lane_segments.push_back(left);
    map.lane_segments.push_back(right);
    map.lane_segments.push_back(back);
  }
  std::sort(map.lane_segments.begin(), map.lane_segments.end(),
            [](const LaneSegment& a, const LaneSegment& b) { return a.id < b.id; });
  PedestrianCrossing crossing;
  crossing.id = 100;
  crossing.edge1 = {Eigen::Vector3d(5, -3.5, 0), Eigen::Vector3d(5, 7, 0)};
  crossing.edge2 = {Eigen::Vector3d(8, -3.5, 0), Eigen::Vector3d(8, 7, 0)};
  map.pedestrian_crossings.push_back(crossing);
  DrivableArea area;
  area.id = 1;
  area.boundary = {{-45, -3.5, 0}, {45, -3.5, 0}, {45, 7, 0}, {-45, 7, 0}};
  map.drivable_areas.push_back(area);
  map.rebuild_predecessors();
  map.reindex();
  return map;
}

}  // namespace tbv::testing
