#pragma once
// The `perturb:` config section (configs/default.yaml documents every key; the method is
// docs/method.md §7, the deviations docs/stages/perturb.md).
#include <string_view>

#include "core/options.h"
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
  // Defaults: the declarations of core/option_table.cpp.
  double nonfringe_m = option_default<double>("perturb.fringe_m");  // "non-fringe" = within this (l-inf)
  int walk_length = option_default<int>("perturb.walk_length");     // successor walk of the marking changes
  int bike_lane_walk_length = option_default<int>("perturb.bike_lane_walk_length");
  int max_attempts = option_default<int>("perturb.max_attempts");  // then a type is impossible
  double crosswalk_intersection_weight = option_default<double>("perturb.crosswalk_intersection_weight");
  double crosswalk_other_weight = option_default<double>("perturb.crosswalk_other_weight");
  int crosswalk_centerline_points = option_default<int>("perturb.crosswalk_centerline_points");
  double crosswalk_width_mean_m = option_default<double>("perturb.crosswalk_width_mean_m");
  double crosswalk_width_sigma_m = option_default<double>("perturb.crosswalk_width_sigma_m");
  double crosswalk_width_min_m = option_default<double>("perturb.crosswalk_width_min_m");
  double crosswalk_width_max_m = option_default<double>("perturb.crosswalk_width_max_m");
  double crosswalk_max_iou = option_default<double>("perturb.crosswalk_max_iou");
  BikeLaneStyle bike_lane_style = BikeLaneStyle::SplitLane;  // option perturb.bike_lane_style
  bool structure_change_allows_implicit = option_default<bool>("perturb.structure_change_allows_implicit");

  /// Reads perturb.* (every key optional); tbv::Error naming the config and the key for an
  /// invalid value.
  static PerturbOptions from_config(const Config& config);
};

/// The local map the perturbations edit: lanes within `lane_range_m` (the canvas half extent),
/// non-fringe radius and crosswalk `nearby` radius = options.nonfringe_m.
LocalMapOptions perturb_local_map_options(double lane_range_m, const PerturbOptions& options);

}  // namespace tbv
