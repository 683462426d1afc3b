#include "egoview/egoview_options.h"

#include "core/config.h"
#include "core/error.h"

namespace tbv {
EgoViewOptions EgoViewOptions::from_config(const Config& config) {
  EgoViewOptions o;
  o.camera = config.get_or<std::string>("egoview.camera", o.camera);
  TBV_CHECK(!o.camera.empty(), config.origin(), "key 'egoview.camera' must not be empty");
  o.near_plane_m = config.positive_or("egoview.near_plane_m", o.near_plane_m);
  o.line_width_m = config.positive_or("egoview.line_width_m", o.line_width_m);
  o.double_line_offset_m = config.positive_or("egoview.double_line_offset_m", o.double_line_offset_m);
  o.dash_length_m = config.positive_or("egoview.dash_length_m", o.dash_length_m);
  o.dash_gap_m = config.positive_or("egoview.dash_gap_m", o.dash_gap_m);
  o.crosswalk_stripe_m = config.positive_or("egoview.crosswalk_stripe_m", o.crosswalk_stripe_m);
  o.boundary_samples = config.get_or<int>("egoview.boundary_samples", o.boundary_samples);
  TBV_CHECK(o.boundary_samples >= 2 && o.boundary_samples <= 100000, config.origin(),
            "key 'egoview.boundary_samples' must be in 2..100000 (got {})", o.boundary_samples);
  o.max_edge_m = config.positive_or("egoview.max_edge_m", o.max_edge_m);
  o.line_step_m = config.positive_or("egoview.line_step_m", o.line_step_m);
  o.drivable_area_range_m = config.positive_or("egoview.drivable_area_range_m", o.drivable_area_range_m);
  o.occlusion = config.get_or<bool>("egoview.occlusion", o.occlusion);
  o.slack_m = config.get_or<double>("egoview.slack_m", o.slack_m);
  TBV_CHECK(o.slack_m >= 0.0 && o.slack_m < 1e6, config.origin(),
            "key 'egoview.slack_m' must be >= 0 (got {})", o.slack_m);
  o.slack_min_range_m = config.positive_or("egoview.slack_min_range_m", o.slack_min_range_m);
  o.draw_without_depth = config.get_or<bool>("egoview.draw_without_depth", o.draw_without_depth);
  o.gate_spacing_m = config.positive_or("egoview.gate_spacing_m", o.gate_spacing_m);
  o.gate_occlusion = config.get_or<bool>("egoview.gate_occlusion", o.gate_occlusion);
  o.occlusion_aware_labels = config.get_or<bool>("egoview.occlusion_aware_labels", o.occlusion_aware_labels);
  return o;
}

}  // namespace tbv
