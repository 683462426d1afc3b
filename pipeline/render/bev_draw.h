#pragma once
// Drawing city-frame geometry onto a BEV canvas image (CV_8UC3 RGB or CV_8UC1 of the canvas
// size): transform through BevCanvas, clip to the canvas plus a margin in double precision
// (untrusted far-away coordinates never reach the integer raster code), then either
//  * AntiAliased (default): exact-area coverage (render/coverage_raster.h), sub-pixel exact,
//    fractional stroke widths; or
//  * Hard: OpenCV LINE_8 with kDrawShift fractional-bit vertices (no blending; for comparison
//    with the reference's hard-edged fillPoly).
#include <opencv2/core.hpp>

#include <memory>

#include "geometry/polyline.h"
#include "render/bev_canvas.h"
#include "render/coverage_raster.h"
#include "render/lane_mark_style.h"

namespace tbv {

/// Fractional bits of the vertices handed to OpenCV in Hard mode (1/256 px).
inline constexpr int kDrawShift = 8;

enum class EdgeMode : std::uint8_t { AntiAliased, Hard };

/// Paints onto one canvas image. Holds two canvas-sized float buffers (about 32 MB at 2001 px):
/// make one per image, not one per entity. Not thread-safe; use one per thread.
class BevPainter {
 public:
  /// `image` must outlive the painter and be CV_8UC3 or CV_8UC1 of canvas.size_px() squared.
  /// `rows` (AntiAliased only) restricts drawing to those pixel rows: each of them comes out
  /// exactly as when drawing everything (CoverageRaster::set_row_window), the others untouched.
  BevPainter(cv::Mat& image, const BevCanvas& canvas, EdgeMode edges = EdgeMode::AntiAliased,
             cv::Range rows = cv::Range::all());
  ~BevPainter();
  BevPainter(const BevPainter&) = delete;
  BevPainter& operator=(const BevPainter&) = delete;

  /// Fills a city-frame ring (open or closed). False when nothing of it reaches the canvas.
  bool fill_polygon(const Polyline2& ring, Rgb colour);
  /// Fills several rings of one colour as ONE shape (their union, blended once), so rings that
  /// share an edge show no seam. Returns how many reached the canvas.
  int fill_polygons(const std::vector<Polyline2>& rings, Rgb colour);
  /// Strokes a city-frame polyline `width_px` wide with round caps and joins, as one shape (no
  /// double blending where pieces overlap). False when nothing of it reaches the canvas.
  bool stroke_polyline(const Polyline2& polyline, Rgb colour, double width_px);

  const BevCanvas& canvas() const { return canvas_; }
  cv::Mat& image() { return image_; }
  EdgeMode edges() const { return edges_; }

 private:
  /// True when pixels with this bounding box (pixel rows min_y .. max_y) cannot reach a drawn row.
  bool misses_rows(double min_y, double max_y) const;

  cv::Mat& image_;
  BevCanvas canvas_;
  EdgeMode edges_;
  cv::Range rows_;
  std::unique_ptr<CoverageRaster> coverage_;  // AntiAliased only
};

/// Clips a pixel-space ring to the axis-aligned box [lo, hi]^2 (Sutherland-Hodgman).
Polyline2 clip_ring_to_box(const Polyline2& ring, double lo, double hi);

}  // namespace tbv
