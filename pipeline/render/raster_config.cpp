// Config readers of the render wing, in their own translation unit so that code which never
// reads a config does not pull in the YAML loader.
#include <cmath>

#include "core/config.h"
#include "render/bev_canvas.h"
#include "render/map_rasterizer.h"

namespace tbv {
BevCanvasSpec BevCanvasSpec::from_config(const Config& config) {
  BevCanvasSpec spec;
  spec.resolution_m_per_px = config.positive_or("bev.resolution_m_per_px", spec.resolution_m_per_px);
  spec.half_extent_m = config.positive_or("bev.half_extent_m", spec.half_extent_m);
  spec.centre_rule = config.get_or<bool>("rasterize.reference_window_offset", false)
                         ? CentreRule::ReferenceTruncated
                         : CentreRule::Snapped;
  return spec;
}

MapRasterOptions MapRasterOptions::from_config(const Config& config) {
  MapRasterOptions o;
  o.line_width_m = config.positive_or("rasterize.line_width_m", o.line_width_m);
  o.double_line_width_m = config.positive_or("rasterize.double_line_width_m", o.double_line_width_m);
  o.double_line_offset_m = config.positive_or("rasterize.double_line_offset_m", o.double_line_offset_m);
  o.dash_length_m = config.positive_or("rasterize.dash_length_m", o.dash_length_m);
  o.dash_gap_m = config.positive_or("rasterize.dash_gap_m", o.dash_gap_m);
  o.crosswalk_stripe_m = config.positive_or("rasterize.crosswalk_stripe_m", o.crosswalk_stripe_m);
  o.stop_line_width_m = config.positive_or("rasterize.stop_line_width_m", o.stop_line_width_m);
  o.draw_stop_lines = config.get_or<bool>("rasterize.draw_stop_lines", o.draw_stop_lines);
  o.boundary_samples = config.get_or<int>("rasterize.boundary_samples", o.boundary_samples);
  TBV_CHECK(o.boundary_samples >= 2 && o.boundary_samples <= 100000, config.origin(),
            "key 'rasterize.boundary_samples' must be in 2..100000 (got {})", o.boundary_samples);
  o.anti_alias = config.get_or<bool>("rasterize.anti_alias", o.anti_alias);
  return o;
}

}  // namespace tbv
