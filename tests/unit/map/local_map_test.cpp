#include "map/local_map.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/error.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;
using V2 = Eigen::Vector2d;
using V3 = Eigen::Vector3d;

fs::path map_archive(const fs::path& log_dir) {
  for (const auto& entry : fs::directory_iterator(log_dir / "map"))
    if (entry.path().filename().string().starts_with("log_map_archive_")) return entry.path();
  return {};
}

Eigen::AlignedBox2d box(double x0, double y0, double x1, double y1) {
  return {V2(x0, y0), V2(x1, y1)};
}

LaneSegment straight_lane(std::int64_t id, double x0, double x1, double y) {
  LaneSegment lane;
  lane.id = id;
  lane.left_boundary = {V3(x0, y + 3, 0), V3(x1, y + 3, 0)};
  lane.right_boundary = {V3(x0, y, 0), V3(x1, y, 0)};
  return lane;
}

std::vector<std::int64_t> lane_ids(const LocalMap& local) {
  std::vector<std::int64_t> ids;
  for (const auto& lane : local.lanes) ids.push_back(lane.lane.id);
  return ids;
}

TEST(SpatialGrid, ReturnsBoxesMeetingTheOpenSquare) {
  const SpatialGrid grid({box(0, 0, 1, 1), box(50, 50, 60, 60), box(-100, 0, 100, 1), Eigen::AlignedBox2d()},
                         10.0);
  EXPECT_EQ(grid.size(), 4u);
  EXPECT_EQ(grid.query(V2(0.5, 0.5), 1.0), (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(grid.query(V2(55, 55), 1.0), (std::vector<std::size_t>{1}));
  EXPECT_EQ(grid.query(V2(-90, 5), 4.5), (std::vector<std::size_t>{2}));
  // Open square: a box whose edge is exactly at distance r is not returned.
  EXPECT_EQ(grid.query(V2(3, 0.5), 2.0), (std::vector<std::size_t>{2}));
  EXPECT_EQ(grid.query(V2(2.999, 0.5), 2.0), (std::vector<std::size_t>{0, 2}));
  EXPECT_EQ(grid.query(V2(0, 0), std::numeric_limits<double>::infinity()),
            (std::vector<std::size_t>{0, 1, 2}));
  EXPECT_TRUE(grid.query(V2(1e6, 1e6), 5.0).empty());
  EXPECT_TRUE(grid.query(V2(std::nan(""), 0), 5.0).empty());
  EXPECT_TRUE(grid.query(V2(0, 0), 0.0).empty());
  EXPECT_TRUE(SpatialGrid(std::vector<Eigen::AlignedBox2d>{}).query(V2(0, 0), 5.0).empty());
}

TEST(SpatialGrid, HugeExtentsStayBounded) {
  const SpatialGrid grid({box(-1e15, -1e15, -1e15 + 1, -1e15 + 1), box(1e15, 1e15, 1e15 + 1, 1e15 + 1)}, 1.0);
  EXPECT_GT(grid.cell_size(), 1e6);
  EXPECT_EQ(grid.query(V2(1e15, 1e15), 2.0), (std::vector<std::size_t>{1}));
}

TEST(LocalMapSynthetic, SelectionByBoundarySamplesLinf) {
  VectorMap map;
  map.lane_segments = {straight_lane(1, -100, 100, 0),  // vertices far away, samples pass the centre
                       straight_lane(2, 30, 40, 0),     // entirely outside 20 m
                       straight_lane(3, 19, 25, 0),     // first vertex within 20 m
                       straight_lane(4, -5, 5, 19.5)};  // right boundary at y = 19.5, left at 22.5
  map.lane_segments[0].is_intersection = true;
  map.lane_segments[0].successors = {3, 77};
  PedestrianCrossing near_crossing{10, {V3(14, -1, 0), V3(14, 1, 0)}, {V3(16, -1, 0), V3(16, 1, 0)}};
  PedestrianCrossing far_crossing{11, {V3(16, 0, 0), V3(18, 0, 0)}, {V3(16, 2, 0), V3(18, 2, 0)}};
  map.pedestrian_crossings = {near_crossing, far_crossing};
  map.drivable_areas = {DrivableArea{20, {V3(-5, -5, 0), V3(5, -5, 0), V3(0, 5, 0)}},
                        DrivableArea{21, {V3(500, 500, 0), V3(501, 500, 0), V3(500, 501, 0)}}};
  map.reindex();
  const MapIndex index(map, 7.0);
  for (const MapIndex* idx : {static_cast<const MapIndex*>(nullptr), &index}) {
    const LocalMap local = LocalMap::build(map, V2(0, 0), {}, idx);
    EXPECT_EQ(lane_ids(local), (std::vector<std::int64_t>{1, 3, 4}));
    EXPECT_TRUE(local.contains_lane(3));
    EXPECT_FALSE(local.contains_lane(2));
    EXPECT_FALSE(local.contains_lane(77));
    ASSERT_EQ(local.crossings.size(), 2u);    // all crossings, flagged
    EXPECT_TRUE(local.crossings[0].nearby);   // x = 14 < 15
    EXPECT_FALSE(local.crossings[1].nearby);  // nearest sample x = 16
    EXPECT_EQ(local.nearby_crossing_indices(), std::vector<std::size_t>{0});
    ASSERT_EQ(local.drivable_areas.size(), 1u);
    EXPECT_EQ(local.drivable_areas[0].id, 20);
    EXPECT_EQ(local.nonfringe_lane_ids(),
              (std::vector<std::int64_t>{1}));  // 15 m: lanes 3 (x>=19), 4 (y>=19.5) are fringe
    const auto markings = local.lane_markings();
    ASSERT_EQ(markings.size(), 6u);
    EXPECT_EQ(markings[1].lane_id, 1);
    EXPECT_EQ(markings[1].side, BoundarySide::Right);
    EXPECT_TRUE(local.is_nonfringe(markings[0]));
    EXPECT_FALSE(local.is_nonfringe(markings[5]));
    const auto stops = local.stop_lines();
    ASSERT_EQ(stops.size(), 1u);
    EXPECT_EQ(stops[0][0], V3(-100, 0, 0));
    EXPECT_EQ(stops[0][1], V3(-100, 3, 0));
  }
  // Strictness at the range: lane 4's right boundary sits at y = 19.5, so radius 19.5 drops it.
  LocalMapOptions tight;
  tight.lane_range_m = 19.5;
  EXPECT_EQ(lane_ids(LocalMap::build(map, V2(0, 0), tight, &index)), (std::vector<std::int64_t>{1, 3}));
  VectorMap other = map;
  other.lane_segments.pop_back();
  EXPECT_THROW(LocalMap::build(other, V2(0, 0), {}, &index), Error);
}

TEST(LocalMapSynthetic, LookupAfterEditing) {
  VectorMap map;
  map.lane_segments = {straight_lane(1, -10, 10, 0), straight_lane(2, -10, 10, 3)};
  map.reindex();
  LocalMap local = LocalMap::build(map, V2(0, 0));
  ASSERT_NE(local.find_lane(2), nullptr);
  local.find_lane(2)->render_left = false;
  EXPECT_FALSE(local.lanes[1].render_left);
  LocalLane bike{straight_lane(-500, -10, 10, 1)};
  local.lanes.push_back(bike);
  EXPECT_TRUE(local.contains_lane(-500));  // stale index still answers
  local.reindex();
  EXPECT_EQ(local.find_lane(-500), &local.lanes[2]);
}

TEST(LocalMapReal, PittsburghFirstPose) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const VectorMap map = VectorMap::load_file(map_archive(data / "av2_sensor" / testing::kSampleLogId));
  const MapIndex index(map);
  const V2 first_pose(5172.668216028519, 2419.102799750701);
  const LocalMap local = LocalMap::build(map, first_pose, {}, &index);
  ASSERT_EQ(local.lanes.size(), 17u);
  EXPECT_EQ(local.lanes[0].lane.id, 38110982);
  EXPECT_EQ(local.lanes[1].lane.id, 38111175);
  EXPECT_EQ(local.nonfringe_lane_ids().size(), 13u);
  EXPECT_EQ(local.stop_lines().size(), 10u);
  ASSERT_EQ(local.crossings.size(), 11u);
  const auto nearby = local.nearby_crossing_indices();
  ASSERT_EQ(nearby.size(), 1u);
  EXPECT_EQ(local.crossings[nearby[0]].crossing.id, 2356003);
  EXPECT_EQ(lane_ids(LocalMap::build(map, V2(5210, 2400), {30.0, 15.0, 5.0, 50}, &index)).size(), 19u);
}

TEST(LocalMapReal, IndexedSelectionEqualsFullScan) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const VectorMap map = VectorMap::load_file(map_archive(data / "av2_sensor" / testing::kSampleLogId));
  const MapIndex index(map, 10.0);
  int non_empty = 0;
  for (double x = 4950; x <= 5460; x += 41.0) {
    for (double y = 2190; y <= 2580; y += 37.0) {
      const LocalMap scanned = LocalMap::build(map, V2(x, y));
      const LocalMap indexed = LocalMap::build(map, V2(x, y), {}, &index);
      ASSERT_EQ(lane_ids(scanned), lane_ids(indexed)) << x << ", " << y;
      for (std::size_t i = 0; i < scanned.crossings.size(); ++i)
        ASSERT_EQ(scanned.crossings[i].nearby, indexed.crossings[i].nearby);
      ASSERT_EQ(scanned.drivable_areas.size(), indexed.drivable_areas.size());
      non_empty += scanned.lanes.empty() ? 0 : 1;
    }
  }
  EXPECT_GT(non_empty, 20);
}

}  // namespace
}  // namespace tbv
