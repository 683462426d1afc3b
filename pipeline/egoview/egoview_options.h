#pragma once
// The `egoview:` config section (configs/default.yaml documents every key; method and
// deviations: docs/stages/egoview.md, docs/method.md §6).
#include <string>

#include "core/options.h"

namespace tbv {

class Config;

struct EgoViewOptions {
  std::string camera = option_default<std::string>("egoview.camera");
  double near_plane_m = option_default<double>(
      "egoview.near_plane_m");  // geometry is clipped to z_cam >= this before projecting
  double line_width_m =
      option_default<double>("egoview.line_width_m");  // every painted line, doubles included (on the ground)
  double double_line_offset_m = option_default<double>(
      "egoview.double_line_offset_m");  // each line of a double mark this far left / right (TbV ego-view)
  double dash_length_m = option_default<double>("egoview.dash_length_m");  // TbV ego-view: 1 m on / 2 m off
  double dash_gap_m = option_default<double>("egoview.dash_gap_m");
  double crosswalk_stripe_m = option_default<double>("egoview.crosswalk_stripe_m");
  int boundary_samples = option_default<int>(
      "egoview.boundary_samples");  // boundaries resampled by 2-D arc length before styling
  double max_edge_m =
      option_default<double>("egoview.max_edge_m");  // polygons: triangles subdivided until edges <= this
  double line_step_m =
      option_default<double>("egoview.line_step_m");  // strokes: centreline densified to steps <= this
  double drivable_area_range_m = option_default<double>(
      "egoview.drivable_area_range_m");  // drivable area drawn within this l-inf box of the ego
  bool occlusion = option_default<bool>("egoview.occlusion");  // per-pixel LiDAR depth test
  double slack_m =
      option_default<double>("egoview.slack_m");  // slack = slack_m * d / max(d_max, slack_min_range_m)
  double slack_min_range_m = option_default<double>("egoview.slack_min_range_m");
  bool draw_without_depth = option_default<bool>(
      "egoview.draw_without_depth");  // pixels without LiDAR support: false = not drawn (reference)
  double gate_spacing_m = option_default<double>(
      "egoview.gate_spacing_m");  // changed geometry densified to this for the visibility gate
  bool gate_occlusion =
      option_default<bool>("egoview.gate_occlusion");  // the gate also requires the depth test (TbV: false)
  bool occlusion_aware_labels = option_default<bool>(
      "egoview.occlusion_aware_labels");  // a sample's real-change label uses the occlusion-aware visibility

  /// Reads egoview.* (every key optional, defaults above); tbv::Error naming the key.
  static EgoViewOptions from_config(const Config& config);
};

}  // namespace tbv
