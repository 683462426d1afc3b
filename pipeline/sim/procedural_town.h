#pragma once
// A small procedural town: one 4-way intersection with four arms (east/west: 2 lanes per
// direction; north/south: 1 lane per direction plus a bike lane each way; the north arm bends
// gently by 30 degrees), crosswalks and stop-line positions on every arm, and an AV2-style lane
// graph (36 m segments, successors/predecessors, same-direction neighbours, opposite-direction
// innermost lanes naming each other as left neighbours, intersection lanes with
// is_intersection = true and NONE marks). Coordinates are city metres around (1200, 2200),
// rounded to 1 cm like real AV2 maps.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "map/vector_map.h"
#include "sim/ground_surface.h"
#include "sim/sim_types.h"

namespace tbv::sim {

struct TownParams {
  Eigen::Vector2d center{1200.0, 2200.0};
  double lane_width_ew_m = 3.5;  // east/west road
  int lanes_ew = 2;              // per direction
  double lane_width_ns_m = 3.6;  // north/south road
  int lanes_ns = 1;
  double bike_width_m = 1.8;  // bike lane on both sides of the north/south road
  double arm_length_m = 190.0;
  double segment_length_m = 36.0;  // lane segments are split at these arc lengths
  double north_curve_start_m = 40.0;
  double north_curve_length_m = 100.0;
  double north_curve_deg = -30.0;  // heading change of the north arm (negative: bends east)
  double corner_margin_m = 1.5;    // intersection box beyond the crossing road's edge
  double crosswalk_start_m = 0.5;  // arm arc length of the crosswalk's near edge
  double crosswalk_width_m = 3.0;
  double stop_gap_m = 1.0;  // crosswalk far edge -> stop line / intersection entry
  int parked_cars = 6;
  // Cars parked in the bike lanes of the north/south road, over the line between the bike lane
  // and the traffic lane, just past the crosswalk: they stand on markings, so the ego-view's
  // occlusion test has something to hide.
  int kerb_cars = 2;
};

/// One drivable path through the lane graph: approach segments, one intersection lane, exit.
struct TownRoute {
  std::vector<std::int64_t> lane_ids;
  std::size_t intersection_index = 0;  // index in lane_ids of the intersection lane
  std::string movement;                // "left", "right", "straight"
  int from_arm = 0, to_arm = 0;
};

/// Per-arm description kept for painting, changes and the truth file.
struct TownArm {
  std::string name;         // east, north, west, south
  Polyline2 centerline;     // 1 m samples from the intersection box edge outwards
  double half_width_m = 0;  // kerb to kerb / 2
  double entry_s_m = 0;     // arc length of the stop line / intersection entry
  std::vector<std::int64_t> crosswalk_ids;
  /// City point at arc length s and lateral offset (positive = left of the outward direction).
  Eigen::Vector2d point(double s, double offset) const;
  Eigen::Vector2d tangent(double s) const;
};

struct Town {
  VectorMap map;
  AnalyticGroundParams ground;
  std::vector<TownArm> arms;
  std::vector<TownRoute> routes;
  std::vector<SimBox> boxes;
  /// Stop lines painted in the world: (first right-boundary point, first left-boundary point) of
  /// every intersection lane's entry, merged per arm into one line across the inbound lanes.
  std::vector<std::array<Eigen::Vector2d, 2>> stop_lines;
};

/// Builds the town; `seed` only moves the parked cars and the ground's wave phase.
Town build_procedural_town(const TownParams& params, std::uint64_t seed);

}  // namespace tbv::sim
