// The six changes and their helpers on the hand-made road of synthetic_road.h, where every
// expected edit can be written down exactly.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "geometry/polygon.h"
#include "perturb/mark_substitution.h"
#include "perturb/perturbations.h"
#include "synthetic_road.h"

namespace tbv {
namespace {

LocalMap road_at(const Eigen::Vector2d& centre, const VectorMap& map) {
  return LocalMap::build(map, centre, perturb_local_map_options(20.0, PerturbOptions{}));
}

struct Road : ::testing::Test {
  VectorMap map = testing::synthetic_road();
  LocalMap local = road_at({0.0, 0.0}, map);
  PerturbOptions options;
};

TEST_F(Road, LocalMapHoldsAllNineLanes) {
  EXPECT_EQ(local.lanes.size(), 9u);
}

TEST_F(Road, SuccessorWalkFollowsTheChain) {
  PerturbRng rng(1);
  EXPECT_EQ(successor_walk(local, 11, 3, rng), (std::vector<std::int64_t>{11, 12, 13}));
  EXPECT_EQ(successor_walk(local, 12, 3, rng), (std::vector<std::int64_t>{12, 13}));
  EXPECT_EQ(successor_walk(local, 33, 2, rng), (std::vector<std::int64_t>{33, 32}));
}

TEST_F(Road, SuccessorWalkStopsWhenASuccessorIsOutsideTheLocalMap) {
  // Centred at x = -40 only the first segment (x <= -15) is selected: 11's successor 12 is not.
  const LocalMap left = road_at({-40.0, 0.0}, map);
  ASSERT_TRUE(left.contains_lane(11));
  ASSERT_FALSE(left.contains_lane(12));
  PerturbRng rng(1);
  EXPECT_EQ(successor_walk(left, 11, 3, rng), (std::vector<std::int64_t>{11}));
}

TEST_F(Road, SidePropagationSameDirectionUsesTheNeighboursOppositeSide) {
  const auto sides = propagated_sides(local, {11, 12}, BoundarySide::Right);
  const std::vector<BoundaryRef> expected = {{11, BoundarySide::Right},
                                             {21, BoundarySide::Left},
                                             {12, BoundarySide::Right},
                                             {22, BoundarySide::Left}};
  EXPECT_EQ(sides, expected);
}

TEST_F(Road, SidePropagationOppositeDirectionUsesTheSameSide) {
  const auto sides = propagated_sides(local, {12}, BoundarySide::Left);
  const std::vector<BoundaryRef> expected = {{12, BoundarySide::Left}, {32, BoundarySide::Left}};
  EXPECT_EQ(sides, expected);
}

TEST_F(Road, RightmostLane) {
  EXPECT_EQ(rightmost_lane(local, 12), std::optional<std::int64_t>(22));
  EXPECT_EQ(rightmost_lane(local, 22), std::optional<std::int64_t>(22));
  EXPECT_EQ(rightmost_lane(local, 32), std::optional<std::int64_t>(32));
}

TEST_F(Road, DeleteCrosswalkRemovesTheOnlyNearbyOne) {
  const Perturbation p = apply_change(ChangeType::DeleteCrosswalk, local, options, 9);
  ASSERT_TRUE(p.ok) << p.reason;
  EXPECT_TRUE(p.map.crossings.empty());
  EXPECT_EQ(p.entities, (std::vector<std::int64_t>{100}));
  EXPECT_EQ(p.old_state.at(0).at("id"), 100);
  EXPECT_NEAR(p.change_box.min().x(), 5.0, 1e-9);
  EXPECT_NEAR(p.change_box.max().x(), 8.0, 1e-9);
}

TEST_F(Road, DeleteCrosswalkIsImpossibleWhenNoneIsWithin15m) {
  // At x = -30 the crosswalk (x >= 5) is 35 m away.
  const Perturbation p = apply_change(ChangeType::DeleteCrosswalk, road_at({-30.0, 0.0}, map), options, 9);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.reason, "no crosswalk within 15 m");
  EXPECT_EQ(p.attempts, 0);
}

TEST_F(Road, InsertedCrosswalksSpanTheRoadOrthogonallyAndMissTheRealOne) {
  for (std::uint64_t seed = 0; seed < 50; ++seed) {
    const Perturbation p = apply_change(ChangeType::InsertCrosswalk, local, options, seed);
    ASSERT_TRUE(p.ok) << seed << ": " << p.reason;
    ASSERT_EQ(p.map.crossings.size(), 2u);
    const PedestrianCrossing& c = p.map.crossings.back().crossing;
    EXPECT_EQ(c.id, kSyntheticCrosswalkId);
    // Across the road: the road spans y in [-3.5, 7] everywhere, along +-y.
    const Eigen::Vector2d e1 = (c.edge1[1] - c.edge1[0]).head<2>();
    EXPECT_NEAR(e1.norm(), 10.5, 1e-6) << seed;
    EXPECT_NEAR(std::abs(e1.x()), 0.0, 1e-6) << seed;
    EXPECT_NEAR(std::min(c.edge1[0].y(), c.edge1[1].y()), -3.5, 1e-6);
    EXPECT_NEAR(std::max(c.edge1[0].y(), c.edge1[1].y()), 7.0, 1e-6);
    const double width = (c.edge2[0] - c.edge1[0]).head<2>().norm();
    EXPECT_GE(width, 2.0);
    EXPECT_LE(width, 4.0);
    EXPECT_NEAR(width, p.parameters.at("width_m").get<double>(), 1e-9);
    const auto hull = [](const PedestrianCrossing& x) {
      return convex_hull(
          {x.edge1[0].head<2>(), x.edge1[1].head<2>(), x.edge2[0].head<2>(), x.edge2[1].head<2>()});
    };
    EXPECT_LT(convex_iou(hull(c), hull(map.pedestrian_crossings[0])), 0.05);
    // The waypoint edge is on the fringe-free side of the ego: within 15 m (+ the 4 m width).
    EXPECT_LT(std::abs(c.edge1[0].x()), 15.0 + 1.0);
  }
}

TEST_F(Road, InsertCrosswalkGivesUpAfterMaxAttempts) {
  // A real crosswalk over x in [-18, 20] contains every candidate (waypoints within 15 m, up to
  // 4 m wide), so each has IoU = width / 38 >= 2 / 38 > 0.05.
  VectorMap covered = map;
  covered.pedestrian_crossings[0].edge1 = {Eigen::Vector3d(-18, -3.5, 0), Eigen::Vector3d(-18, 7, 0)};
  covered.pedestrian_crossings[0].edge2 = {Eigen::Vector3d(20, -3.5, 0), Eigen::Vector3d(20, 7, 0)};
  options.max_attempts = 25;
  const Perturbation p = apply_change(ChangeType::InsertCrosswalk, road_at({0, 0}, covered), options, 3);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.reason, "no valid crosswalk after 25 attempts");
  EXPECT_EQ(p.attempts, 25);
}

TEST_F(Road, DeleteLaneMarkingTurnsOffExactlyTheWalkedSides) {
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    const Perturbation p = apply_change(ChangeType::DeleteLaneMarking, local, options, seed);
    ASSERT_TRUE(p.ok);
    for (const LocalLane& lane : p.map.lanes) {
      const bool left_edited = std::count(p.edited_sides.begin(), p.edited_sides.end(),
                                          BoundaryRef{lane.lane.id, BoundarySide::Left}) > 0;
      const bool right_edited = std::count(p.edited_sides.begin(), p.edited_sides.end(),
                                           BoundaryRef{lane.lane.id, BoundarySide::Right}) > 0;
      EXPECT_EQ(lane.render_left, !left_edited) << lane.lane.id;
      EXPECT_EQ(lane.render_right, !right_edited) << lane.lane.id;
    }
    // Every walked lane of the seed's chain is edited on the seed side, plus its neighbour.
    EXPECT_EQ(p.edited_sides.size() % 2, 0u) << "all sides here are shared";
  }
}

TEST_F(Road, ColourChangeUsesTheTableAndTouchesOnlyTheChain) {
  for (std::uint64_t seed = 0; seed < 30; ++seed) {
    const Perturbation p = apply_change(ChangeType::ChangeLaneMarkingColor, local, options, seed);
    ASSERT_TRUE(p.ok);
    const auto old_type = *parse_lane_mark_type(p.parameters.at("seed_mark_type").get<std::string>());
    const auto new_type = *parse_lane_mark_type(p.parameters.at("new_mark_type").get<std::string>());
    const auto table = colour_substitutes(old_type, options.structure_change_allows_implicit);
    EXPECT_NE(std::find(table.begin(), table.end(), new_type), table.end());
    for (const LocalLane& lane : p.map.lanes) {
      const LaneSegment& before = local.find_lane(lane.lane.id)->lane;
      for (const BoundarySide side : {BoundarySide::Left, BoundarySide::Right}) {
        const bool edited =
            std::count(p.edited_sides.begin(), p.edited_sides.end(), BoundaryRef{lane.lane.id, side}) > 0;
        const LaneMarkType now = side == BoundarySide::Left ? lane.lane.left_mark : lane.lane.right_mark;
        const LaneMarkType was = side == BoundarySide::Left ? before.left_mark : before.right_mark;
        EXPECT_EQ(now, edited ? new_type : was);
      }
    }
  }
}

TEST_F(Road, StructureChangeOfImplicitMarkingsFollowsTheOption) {
  VectorMap implicit = map;
  for (LaneSegment& lane : implicit.lane_segments) lane.left_mark = lane.right_mark = LaneMarkType::None;
  implicit.reindex();
  const LocalMap plain = road_at({0, 0}, implicit);
  options.structure_change_allows_implicit = false;
  const Perturbation no = apply_change(ChangeType::ChangeLaneBoundaryDashSolid, plain, options, 1);
  EXPECT_FALSE(no.ok);
  EXPECT_EQ(no.reason, "no painted non-fringe marking with a dash/solid substitute");
  options.structure_change_allows_implicit = true;
  const Perturbation yes = apply_change(ChangeType::ChangeLaneBoundaryDashSolid, plain, options, 1);
  ASSERT_TRUE(yes.ok);
  const std::string t = yes.parameters.at("new_mark_type").get<std::string>();
  EXPECT_TRUE(t == "SOLID_WHITE" || t == "DASHED_WHITE") << t;
  const Perturbation deleted = apply_change(ChangeType::DeleteLaneMarking, plain, options, 1);
  EXPECT_FALSE(deleted.ok);
  EXPECT_EQ(deleted.reason, "no painted non-fringe marking");
}

// One class per distinct edit: under either structure rule no (from, to) pair is in both the
// colour and the dash/solid table. The paper's rule moves NONE -> SOLID_WHITE and NONE ->
// DASHED_WHITE from the colour table to the dash/solid one; the reference's rule leaves the
// reference's colour table whole (10 entries for NONE) and gives NONE no dash/solid entry.
TEST(MarkSubstitution, ColourAndStructureTablesAreDisjoint) {
  for (const bool implicit : {true, false}) {
    for (const LaneMarkType from : kAllLaneMarkTypes) {
      const auto colour = colour_substitutes(from, implicit);
      const auto structure = structure_substitutes(from, implicit);
      for (const LaneMarkType to : colour) {
        EXPECT_EQ(std::count(structure.begin(), structure.end(), to), 0)
            << to_string(from) << " -> " << to_string(to) << " is in both tables";
        EXPECT_EQ(mark_edit_class(from, to, implicit), ChangeType::ChangeLaneMarkingColor);
      }
      for (const LaneMarkType to : structure)
        EXPECT_EQ(mark_edit_class(from, to, implicit), ChangeType::ChangeLaneBoundaryDashSolid);
    }
  }
  EXPECT_EQ(colour_substitutes(LaneMarkType::None, false).size(), 10u);
  EXPECT_EQ(colour_substitutes(LaneMarkType::None, true).size(), 8u);
  EXPECT_TRUE(structure_substitutes(LaneMarkType::None, false).empty());
  EXPECT_EQ(mark_edit_class(LaneMarkType::None, LaneMarkType::SolidWhite, true),
            ChangeType::ChangeLaneBoundaryDashSolid);
  EXPECT_EQ(mark_edit_class(LaneMarkType::None, LaneMarkType::SolidWhite, false),
            ChangeType::ChangeLaneMarkingColor);
  EXPECT_EQ(mark_edit_class(LaneMarkType::SolidWhite, LaneMarkType::SolidWhite, true), std::nullopt);
}

TEST_F(Road, ColourChangeIsImpossibleWithoutATableEntry) {
  VectorMap blue = map;
  for (LaneSegment& lane : blue.lane_segments) lane.left_mark = lane.right_mark = LaneMarkType::SolidBlue;
  const Perturbation p = apply_change(ChangeType::ChangeLaneMarkingColor, road_at({0, 0}, blue), options, 1);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.reason, "no non-fringe marking with a colour substitute");
}

TEST_F(Road, SplitBikeLaneHalvesTheRightmostLanes) {
  const Perturbation p = apply_change(ChangeType::AddBikeLane, local, options, 4);
  ASSERT_TRUE(p.ok) << p.reason;
  const auto path = p.parameters.at("path").get<std::vector<std::int64_t>>();
  ASSERT_FALSE(path.empty());
  for (std::size_t i = 0; i < path.size(); ++i) {
    const std::int64_t id = path[i];
    // Rightmost lanes of the +x direction (21..23) or of the -x direction (31..33).
    EXPECT_FALSE(local.find_lane(id)->lane.right_neighbor.has_value()) << id;
    const LaneSegment& vehicle = p.map.find_lane(id)->lane;
    const LaneSegment& bike = p.map.find_lane(kFirstBikeLaneId + static_cast<std::int64_t>(i))->lane;
    EXPECT_EQ(vehicle.lane_type, LaneType::Vehicle);
    EXPECT_EQ(bike.lane_type, LaneType::Bike);
    EXPECT_EQ(vehicle.right_mark, LaneMarkType::SolidWhite);
    EXPECT_EQ(bike.left_mark, LaneMarkType::SolidWhite);
    EXPECT_EQ(bike.right_mark, local.find_lane(id)->lane.right_mark);
    EXPECT_EQ(bike.right_boundary, local.find_lane(id)->lane.right_boundary);
    EXPECT_EQ(vehicle.right_boundary, bike.left_boundary);
    EXPECT_EQ(vehicle.right_neighbor, std::optional<std::int64_t>(bike.id));
    // Half width: the centre line lies halfway between the original boundaries.
    const double y_right = local.find_lane(id)->lane.right_boundary.front().y();
    const double y_left = local.find_lane(id)->lane.left_boundary.front().y();
    EXPECT_NEAR(bike.left_boundary.front().y(), 0.5 * (y_right + y_left), 1e-9);
  }
  EXPECT_EQ(p.map.lanes.size(), local.lanes.size() + path.size());
}

TEST_F(Road, ReferenceOverlayBikeLaneKeepsTheLane) {
  options.bike_lane_style = BikeLaneStyle::ReferenceOverlay;
  const Perturbation p = apply_change(ChangeType::AddBikeLane, local, options, 4);
  ASSERT_TRUE(p.ok);
  const auto path = p.parameters.at("path").get<std::vector<std::int64_t>>();
  for (std::size_t i = 0; i < path.size(); ++i) {
    EXPECT_EQ(p.map.find_lane(path[i])->lane, local.find_lane(path[i])->lane);
    const LaneSegment& bike = p.map.find_lane(kFirstBikeLaneId + static_cast<std::int64_t>(i))->lane;
    EXPECT_EQ(bike.left_mark, LaneMarkType::SolidWhite);
    EXPECT_EQ(bike.right_mark, LaneMarkType::SolidWhite);
    EXPECT_TRUE(bike.successors.empty());
  }
}

TEST_F(Road, BikeLaneIsImpossibleWhenOneExists) {
  VectorMap with_bike = map;
  with_bike.lane_segments[0].lane_type = LaneType::Bike;
  const Perturbation p = apply_change(ChangeType::AddBikeLane, road_at({0, 0}, with_bike), options, 4);
  EXPECT_FALSE(p.ok);
  EXPECT_EQ(p.reason, "a BIKE lane already exists");
}

TEST_F(Road, SameSeedSameChange) {
  for (const ChangeType type : kSyntheticChanges) {
    const Perturbation a = apply_change(type, local, options, 77);
    const Perturbation b = apply_change(type, local, options, 77);
    EXPECT_EQ(sidecar_json(a, "log", 1, {0, 0}).dump(), sidecar_json(b, "log", 1, {0, 0}).dump());
  }
}

TEST_F(Road, SidecarSchema) {
  const Perturbation p = apply_change(ChangeType::DeleteCrosswalk, local, options, 0x1234);
  const auto j = sidecar_json(p, "log", 315966265259836000, {1.5, 2.5});
  EXPECT_EQ(j.at("format"), "tbvgen.perturbation/1");
  EXPECT_EQ(j.at("change_type"), "delete_crosswalk");
  EXPECT_EQ(j.at("class_index"), 1);
  EXPECT_EQ(j.at("status"), "ok");
  EXPECT_TRUE(j.at("reason").is_null());
  EXPECT_EQ(j.at("seed"), "0000000000001234");
  EXPECT_EQ(j.at("timestamp_ns").get<std::int64_t>(), 315966265259836000);
  EXPECT_EQ(j.at("entities"), nlohmann::json::array({100}));
  EXPECT_EQ(j.at("old").size(), 1u);
  EXPECT_TRUE(j.at("new").empty());
  EXPECT_EQ(j.at("change_box").size(), 4u);
}

TEST(PerturbOptions, ReadsAndValidatesTheSection) {
  Config config =
      Config::from_yaml("perturb:\n  max_attempts: 7\n  bike_lane_style: reference_overlay\n", "t.yaml");
  const PerturbOptions o = PerturbOptions::from_config(config);
  EXPECT_EQ(o.max_attempts, 7);
  EXPECT_EQ(o.bike_lane_style, BikeLaneStyle::ReferenceOverlay);
  EXPECT_EQ(o.walk_length, 3);
  config.set("perturb.bike_lane_style", "sideways");
  EXPECT_THROW(PerturbOptions::from_config(config), Error);
  config.set("perturb.bike_lane_style", "split_lane");
  config.set("perturb.max_attempts", 0);
  EXPECT_THROW(PerturbOptions::from_config(config), Error);
}

}  // namespace
}  // namespace tbv
