#pragma once
// The `egoview:` config section (configs/default.yaml documents every key; method and
// deviations: docs/stages/egoview.md, docs/method.md §6).
#include <string>

namespace tbv {

class Config;

struct EgoViewOptions {
  std::string camera = "ring_front_center";
  double near_plane_m = 0.5;           // geometry is clipped to z_cam >= this before projecting
  double line_width_m = 0.15;          // every painted line, doubles included (on the ground)
  double double_line_offset_m = 0.19;  // each line of a double mark this far left / right (TbV ego-view)
  double dash_length_m = 1.0;          // TbV ego-view: 1 m on / 2 m off
  double dash_gap_m = 2.0;
  double crosswalk_stripe_m = 0.5;
  int boundary_samples = 100;            // boundaries resampled by 2-D arc length before styling
  double max_edge_m = 1.5;               // polygons: triangles subdivided until edges <= this
  double line_step_m = 0.5;              // strokes: centreline densified to steps <= this
  double drivable_area_range_m = 100.0;  // drivable area drawn within this l-inf box of the ego
  bool occlusion = true;                 // per-pixel LiDAR depth test
  double slack_m = 3.0;                  // slack = slack_m * d / max(d_max, slack_min_range_m)
  double slack_min_range_m = 30.0;
  bool draw_without_depth = false;     // pixels without LiDAR support: false = not drawn (reference)
  double gate_spacing_m = 0.10;        // changed geometry densified to this for the visibility gate
  bool gate_occlusion = true;          // the gate also requires the depth test (TbV: false)
  bool occlusion_aware_labels = true;  // a sample's real-change label uses the occlusion-aware visibility

  /// Reads egoview.* (every key optional, defaults above); tbv::Error naming the key.
  static EgoViewOptions from_config(const Config& config);
};

}  // namespace tbv
