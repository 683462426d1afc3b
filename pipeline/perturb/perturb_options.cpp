#include "perturb/perturb_options.h"

#include <string>

#include "core/config.h"
#include "core/error.h"

namespace tbv {
namespace {

BikeLaneStyle parse_bike_lane_style(const Config& config) {
  return config.option<std::string>("perturb.bike_lane_style") == "split_lane"
             ? BikeLaneStyle::SplitLane
             : BikeLaneStyle::ReferenceOverlay;
}

}  // namespace

std::string_view to_string(BikeLaneStyle style) {
  return style == BikeLaneStyle::SplitLane ? "split_lane" : "reference_overlay";
}

PerturbOptions PerturbOptions::from_config(const Config& config) {
  PerturbOptions o;
  o.nonfringe_m = config.option<double>("perturb.fringe_m");
  o.walk_length = config.option<int>("perturb.walk_length");
  o.bike_lane_walk_length = config.option<int>("perturb.bike_lane_walk_length");
  o.max_attempts = config.option<int>("perturb.max_attempts");
  o.crosswalk_intersection_weight = config.option<double>("perturb.crosswalk_intersection_weight");
  o.crosswalk_other_weight = config.option<double>("perturb.crosswalk_other_weight");
  o.crosswalk_centerline_points = config.option<int>("perturb.crosswalk_centerline_points");
  o.crosswalk_width_mean_m = config.option<double>("perturb.crosswalk_width_mean_m");
  o.crosswalk_width_sigma_m = config.option<double>("perturb.crosswalk_width_sigma_m");
  o.crosswalk_width_min_m = config.option<double>("perturb.crosswalk_width_min_m");
  o.crosswalk_width_max_m = config.option<double>("perturb.crosswalk_width_max_m");
  TBV_CHECK(o.crosswalk_width_min_m <= o.crosswalk_width_max_m, config.origin(),
            "perturb.crosswalk_width_min_m ({}) must be <= perturb.crosswalk_width_max_m ({})",
            o.crosswalk_width_min_m, o.crosswalk_width_max_m);
  o.crosswalk_max_iou = config.option<double>("perturb.crosswalk_max_iou");
  o.bike_lane_style = parse_bike_lane_style(config);
  o.structure_change_allows_implicit = config.option<bool>("perturb.structure_change_allows_implicit");
  return o;
}

LocalMapOptions perturb_local_map_options(double lane_range_m, const PerturbOptions& options) {
  TBV_CHECK(options.nonfringe_m <= lane_range_m, "perturb",
            "perturb.fringe_m ({} m) must not exceed the local-map range ({} m)", options.nonfringe_m,
            lane_range_m);
  LocalMapOptions local;
  local.lane_range_m = lane_range_m;
  local.fringe_m = lane_range_m - options.nonfringe_m;
  local.crossing_nearby_m = options.nonfringe_m;
  return local;
}

}  // namespace tbv
