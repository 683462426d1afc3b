#pragma once
// The `perturb:` config section (configs/default.yaml documents every key; the method is
// docs/method.md §7, the deviations docs/stages/perturb.md).
#include <string_view>

#include "map/local_map.h"

namespace tbv {

class Config;

/// How add_bike_lane edits the map.
enum class BikeLaneStyle {
  SplitLane,         // the paper: the lane becomes two half-width lanes, VEHICLE left, BIKE right
  ReferenceOverlay,  // the reference code: a right-half BIKE lane drawn over the untouched lane
};
std::string_view to_string(BikeLaneStyle style);

struct PerturbOptions {
  double nonfringe_m = 15.0;  // perturb.fringe_m: "non-fringe" = a sample within this (l-inf)
  int walk_length = 3;        // successor walk for the marking changes
  int bike_lane_walk_length = 5;
  int max_attempts = 100;  // every type gives up (status impossible) after this many
  double crosswalk_intersection_weight = 0.9;
  double crosswalk_other_weight = 0.2;
  int crosswalk_centerline_points = 50;
  double crosswalk_width_mean_m = 3.5;
  double crosswalk_width_sigma_m = 1.0;
  double crosswalk_width_min_m = 2.0;
  double crosswalk_width_max_m = 4.0;
  double crosswalk_max_iou = 0.05;
  BikeLaneStyle bike_lane_style = BikeLaneStyle::SplitLane;
  bool structure_change_allows_implicit = true;

  /// Reads perturb.* (every key optional, defaults above); tbv::Error naming the config and the
  /// key for an invalid value.
  static PerturbOptions from_config(const Config& config);
};

/// The local map the perturbations edit: lanes within `lane_range_m` (the canvas half extent),
/// non-fringe radius and crosswalk `nearby` radius = options.nonfringe_m.
LocalMapOptions perturb_local_map_options(double lane_range_m, const PerturbOptions& options);

}  // namespace tbv
