// Config readers of the render wing, in their own translation unit so that code which never
// reads a config does not pull in the YAML loader.
#include <cmath>

#include "core/config.h"
#include "render/bev_canvas.h"
#include "render/map_rasterizer.h"

namespace tbv {
BevCanvasSpec BevCanvasSpec::from_config(const Config& config) {
  BevCanvasSpec spec;
  spec.resolution_m_per_px = config.option<double>("bev.resolution_m_per_px");
  spec.half_extent_m = config.option<double>("bev.half_extent_m");
  spec.centre_rule = config.option<bool>("rasterize.reference_window_offset") ? CentreRule::ReferenceTruncated
                                                                              : CentreRule::Snapped;
  return spec;
}

MapRasterOptions MapRasterOptions::from_config(const Config& config) {
  MapRasterOptions o;
  o.line_width_m = config.option<double>("rasterize.line_width_m");
  o.double_line_width_m = config.option<double>("rasterize.double_line_width_m");
  o.double_line_offset_m = config.option<double>("rasterize.double_line_offset_m");
  o.dash_length_m = config.option<double>("rasterize.dash_length_m");
  o.dash_gap_m = config.option<double>("rasterize.dash_gap_m");
  o.crosswalk_stripe_m = config.option<double>("rasterize.crosswalk_stripe_m");
  o.stop_line_width_m = config.option<double>("rasterize.stop_line_width_m");
  o.draw_stop_lines = config.option<bool>("rasterize.draw_stop_lines");
  o.boundary_samples = config.option<int>("rasterize.boundary_samples");
  o.anti_alias = config.option<bool>("rasterize.anti_alias");
  return o;
}

}  // namespace tbv
