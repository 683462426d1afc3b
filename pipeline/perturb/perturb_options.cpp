#include "perturb/perturb_options.h"

#include <cmath>
#include <string>

#include "core/config.h"
#include "core/error.h"

namespace tbv {
namespace {

int at_least(const Config& config, const char* key, int fallback, int minimum) {
  const int value = config.get_or<int>(key, fallback);
  TBV_CHECK(value >= minimum && value <= 1'000'000, config.origin(),
            "key '{}' must be in {}..1000000 (got {})", key, minimum, value);
  return value;
}

BikeLaneStyle parse_bike_lane_style(const Config& config) {
  const std::string text = config.get_or<std::string>("perturb.bike_lane_style", "split_lane");
  if (text == "split_lane") return BikeLaneStyle::SplitLane;
  if (text == "reference_overlay") return BikeLaneStyle::ReferenceOverlay;
  fail(config.origin(), "key 'perturb.bike_lane_style' must be split_lane or reference_overlay (got '{}')",
       text);
}

}  // namespace

std::string_view to_string(BikeLaneStyle style) {
  return style == BikeLaneStyle::SplitLane ? "split_lane" : "reference_overlay";
}

PerturbOptions PerturbOptions::from_config(const Config& config) {
  PerturbOptions o;
  o.nonfringe_m = config.positive_or("perturb.fringe_m", o.nonfringe_m);
  o.walk_length = at_least(config, "perturb.walk_length", o.walk_length, 1);
  o.bike_lane_walk_length = at_least(config, "perturb.bike_lane_walk_length", o.bike_lane_walk_length, 1);
  o.max_attempts = at_least(config, "perturb.max_attempts", o.max_attempts, 1);
  o.crosswalk_intersection_weight =
      config.positive_or("perturb.crosswalk_intersection_weight", o.crosswalk_intersection_weight);
  o.crosswalk_other_weight = config.positive_or("perturb.crosswalk_other_weight", o.crosswalk_other_weight);
  o.crosswalk_centerline_points =
      at_least(config, "perturb.crosswalk_centerline_points", o.crosswalk_centerline_points, 3);
  o.crosswalk_width_mean_m = config.positive_or("perturb.crosswalk_width_mean_m", o.crosswalk_width_mean_m);
  o.crosswalk_width_sigma_m =
      config.get_or<double>("perturb.crosswalk_width_sigma_m", o.crosswalk_width_sigma_m);
  TBV_CHECK(std::isfinite(o.crosswalk_width_sigma_m) && o.crosswalk_width_sigma_m >= 0.0, config.origin(),
            "key 'perturb.crosswalk_width_sigma_m' must be >= 0 (got {})", o.crosswalk_width_sigma_m);
  o.crosswalk_width_min_m = config.positive_or("perturb.crosswalk_width_min_m", o.crosswalk_width_min_m);
  o.crosswalk_width_max_m = config.positive_or("perturb.crosswalk_width_max_m", o.crosswalk_width_max_m);
  TBV_CHECK(o.crosswalk_width_min_m <= o.crosswalk_width_max_m, config.origin(),
            "perturb.crosswalk_width_min_m ({}) must be <= perturb.crosswalk_width_max_m ({})",
            o.crosswalk_width_min_m, o.crosswalk_width_max_m);
  o.crosswalk_max_iou = config.positive_or("perturb.crosswalk_max_iou", o.crosswalk_max_iou);
  o.bike_lane_style = parse_bike_lane_style(config);
  o.structure_change_allows_implicit =
      config.get_or<bool>("perturb.structure_change_allows_implicit", o.structure_change_allows_implicit);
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
