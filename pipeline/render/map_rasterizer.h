#pragma once
// The BEV map raster (docs/method.md §5): a local VectorMap drawn on a BevCanvas as a CV_8UC3 RGB
// image, layers back to front:
//   0 background black, 1 drivable areas, 2 lane polygons, 3 lane boundaries (per lane in map
//   order: right then left, each only if flagged), 4 stop lines (intersection lanes),
//   5 crosswalks (striped).
// Every edge is anti-aliased and sub-pixel accurate (exact-area coverage), geometry is clipped
// to the canvas, and the output is deterministic.
// Conventions and deviations from the reference: docs/stages/rasterize.md.
#include <opencv2/core.hpp>

#include <cstdint>
#include <map>

#include "core/options.h"
#include "map/local_map.h"
#include "map/vector_map.h"
#include "render/bev_canvas.h"
#include "render/bev_draw.h"
#include "render/lane_mark_style.h"

namespace tbv {

class Config;

/// Which boundaries of a lane are drawn (perturbations switch them off).
struct LaneRenderFlags {
  bool left = true;
  bool right = true;
  bool operator==(const LaneRenderFlags&) const = default;
};
/// Keyed by lane id; a lane that is absent draws both boundaries.
using RenderFlags = std::map<std::int64_t, LaneRenderFlags>;

/// The `rasterize:` config section (lengths in metres, converted with the canvas resolution).
struct MapRasterOptions {
  double line_width_m = option_default<double>("rasterize.line_width_m");  // single lines: 6 px at 2 cm
  double double_line_width_m =
      option_default<double>("rasterize.double_line_width_m");  // each line of a double mark: 12 px
  double double_line_offset_m = option_default<double>(
      "rasterize.double_line_offset_m");  // +-7.6 px: centre spacing 15.2 px, gap ~3 px
  double dash_length_m = option_default<double>("rasterize.dash_length_m");
  double dash_gap_m = option_default<double>("rasterize.dash_gap_m");
  double crosswalk_stripe_m = option_default<double>("rasterize.crosswalk_stripe_m");
  double stop_line_width_m = option_default<double>("rasterize.stop_line_width_m");  // 25 px
  bool draw_stop_lines = option_default<bool>("rasterize.draw_stop_lines");
  int boundary_samples =
      option_default<int>("rasterize.boundary_samples");  // boundaries resampled by arc length before styling
  bool anti_alias =
      option_default<bool>("rasterize.anti_alias");  // false: hard 8-connected edges (for comparisons)

  /// Reads rasterize.* (every key optional, defaults above); tbv::Error for invalid values.
  static MapRasterOptions from_config(const Config& config);
};

/// What was drawn (entities that touched the canvas), for logs and tests.
struct RasterStats {
  int drivable_areas = 0;
  int lane_polygons = 0;
  int boundary_strokes = 0;
  int stop_lines = 0;
  int crosswalks = 0;
  int crosswalks_unfit = 0;  // rectangle fit failed: skipped with a warning (reference raises)
};

class MapRasterizer {
 public:
  explicit MapRasterizer(MapRasterOptions options = {});

  /// A fresh size_px x size_px CV_8UC3 RGB raster of `map` (all of it; pass the local map).
  cv::Mat render(const VectorMap& map, const BevCanvas& canvas, const RenderFlags& flags = {},
                 RasterStats* stats = nullptr) const;
  /// The same for a LocalMap: its lanes (with their render flags), crossings and drivable areas.
  cv::Mat render(const LocalMap& local, const BevCanvas& canvas, RasterStats* stats = nullptr) const;

  /// render(map, canvas, flags) redrawn only in the pixel rows `rows`, every other row copied from
  /// `outside` (the raster of a map that differs from `map` only inside those rows, e.g. the
  /// positive of a negative). A row's pixels depend only on the geometry crossing that row, so
  /// the result is byte-identical to the full render (tested for every change type); it costs
  /// the share of rows redrawn. Hard-edged mode renders in full.
  cv::Mat render_rows(const VectorMap& map, const BevCanvas& canvas, const RenderFlags& flags,
                      const cv::Mat& outside, cv::Range rows) const;
  cv::Mat render_rows(const LocalMap& local, const BevCanvas& canvas, const cv::Mat& outside,
                      cv::Range rows) const;
  /// render_rows in place: redraws the rows `rows` of `image` (CV_8UC3, the canvas size) from
  /// `local`, leaving the others as they are, and returns the rows it changed (all of them in
  /// hard-edged mode, which renders in full). A caller that redraws several variants of one
  /// raster into one buffer restores only those rows in between, instead of copying the raster.
  cv::Range redraw_rows(const LocalMap& local, const BevCanvas& canvas, cv::Mat& image, cv::Range rows) const;

  // The layers, each drawn through a painter on the canvas image (render() calls them in this
  // order). Public so that previews and tests can compose them.
  void draw_drivable_areas(BevPainter& painter, const VectorMap& map, RasterStats* stats = nullptr) const;
  void draw_lane_polygons(BevPainter& painter, const VectorMap& map, RasterStats* stats = nullptr) const;
  void draw_lane_boundaries(BevPainter& painter, const VectorMap& map, const RenderFlags& flags,
                            RasterStats* stats = nullptr) const;
  void draw_stop_lines(BevPainter& painter, const VectorMap& map, RasterStats* stats = nullptr) const;
  void draw_crosswalks(BevPainter& painter, const VectorMap& map, RasterStats* stats = nullptr) const;

  /// One boundary polyline (city, 3-D; z ignored) with the style of `type` on `side`.
  /// Returns the number of strokes that reached the canvas.
  int draw_boundary(BevPainter& painter, const Polyline3& boundary, LaneMarkType type,
                    BoundarySide side) const;

  const MapRasterOptions& options() const { return options_; }

 private:
  void draw_layers(BevPainter& painter, const VectorMap& map, const RenderFlags& flags,
                   RasterStats* stats) const;

  MapRasterOptions options_;
};

/// The variants of one raster (the negatives of a positive) drawn one after another into one
/// buffer, each as MapRasterizer::render_rows over the base: before a variant is drawn only the
/// rows the previous one redrew are restored from the base, so no variant costs a copy of the
/// whole raster (12 MB at 2001 x 2001) or the fresh pages of one.
class RowRedrawBuffer {
 public:
  RowRedrawBuffer(const MapRasterizer& rasterizer, const cv::Mat& base)
      : rasterizer_(rasterizer), base_(base) {}

  /// `local` drawn over the base in `rows`; the buffer stays valid until the next call.
  const cv::Mat& draw(const LocalMap& local, const BevCanvas& canvas, cv::Range rows) {
    if (buffer_.empty()) {
      base_.copyTo(buffer_);
    } else {
      base_.rowRange(redrawn_).copyTo(buffer_.rowRange(redrawn_));
    }
    redrawn_ = rasterizer_.redraw_rows(local, canvas, buffer_, rows);
    return buffer_;
  }

 private:
  const MapRasterizer& rasterizer_;
  cv::Mat base_;
  cv::Mat buffer_;
  cv::Range redrawn_{0, 0};
};

/// The plain VectorMap + RenderFlags that render(const LocalMap&) draws.
VectorMap vector_map_of(const LocalMap& local, RenderFlags* flags);

/// Shorthand for MapRasterizer(options).render(map, canvas, flags).
cv::Mat render_map_raster(const VectorMap& map, const BevCanvas& canvas, const RenderFlags& flags = {},
                          const MapRasterOptions& options = {});

}  // namespace tbv
