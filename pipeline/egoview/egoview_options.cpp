#include "egoview/egoview_options.h"

#include "core/config.h"
#include "core/error.h"

namespace tbv {
EgoViewOptions EgoViewOptions::from_config(const Config& config) {
  EgoViewOptions o;
  o.camera = config.option<std::string>("egoview.camera");
  o.near_plane_m = config.option<double>("egoview.near_plane_m");
  o.line_width_m = config.option<double>("egoview.line_width_m");
  o.double_line_offset_m = config.option<double>("egoview.double_line_offset_m");
  o.dash_length_m = config.option<double>("egoview.dash_length_m");
  o.dash_gap_m = config.option<double>("egoview.dash_gap_m");
  o.crosswalk_stripe_m = config.option<double>("egoview.crosswalk_stripe_m");
  o.boundary_samples = config.option<int>("egoview.boundary_samples");
  o.max_edge_m = config.option<double>("egoview.max_edge_m");
  o.line_step_m = config.option<double>("egoview.line_step_m");
  o.drivable_area_range_m = config.option<double>("egoview.drivable_area_range_m");
  o.occlusion = config.option<bool>("egoview.occlusion");
  o.slack_m = config.option<double>("egoview.slack_m");
  o.slack_min_range_m = config.option<double>("egoview.slack_min_range_m");
  o.draw_without_depth = config.option<bool>("egoview.draw_without_depth");
  o.gate_spacing_m = config.option<double>("egoview.gate_spacing_m");
  o.gate_occlusion = config.option<bool>("egoview.gate_occlusion");
  o.occlusion_aware_labels = config.option<bool>("egoview.occlusion_aware_labels");
  return o;
}

}  // namespace tbv
