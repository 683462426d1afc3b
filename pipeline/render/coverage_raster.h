#pragma once
// Exact-area anti-aliasing: a polygon's coverage of every pixel (the fraction of the pixel's
// square inside it) computed analytically by signed-area accumulation, then blended onto an
// 8-bit image. Measured: OpenCV's LINE_AA makes a 6 px line about 7.4 px wide (thickness 5
// and 6 draw the same line) and ignores sub-pixel vertex rows in fillPoly, so it cannot give
// the 2 cm geometry the BEV needs; this rasterizer is exact to float rounding.
//
// Coordinates are pixel coordinates with integer values at pixel centres (pixel (c, r) covers
// [c - 0.5, c + 0.5) x [r - 0.5, r + 0.5)). A *shape* is built from primitives and blended
// once by composite(), so its overlapping parts never double-blend:
//  * rings added with add_ring() accumulate their winding (each ring counted +1 inside,
//    whatever its orientation; clamped to 1). Rings that share an edge therefore join without
//    a seam: a whole layer of same-coloured polygons (all lanes) is one shape;
//  * commit_max() closes the rings added so far into one primitive that joins the shape by
//    per-pixel maximum (pieces of a stroke: rectangles and round joins overlap along tangent
//    edges, where summing would over-count the anti-aliased fringe).
#include <opencv2/core.hpp>

#include <vector>

#include "geometry/polyline.h"
#include "render/lane_mark_style.h"

namespace tbv {

class CoverageRaster {
 public:
  CoverageRaster(int width, int height);

  int width() const { return width_; }
  int height() const { return height_; }

  /// Adds one closed ring (implicitly closed, any orientation; non-zero winding, clamped to
  /// full coverage) to the current shape. Vertices must be finite and within a few thousand
  /// pixels of the image (callers clip first).
  void add_ring(const Polyline2& ring);
  /// Resolves the rings added since the last commit into coverage and merges it into the shape
  /// by maximum.
  void commit_max();
  /// Blends the shape onto `image` (CV_8UC3 or CV_8UC1 of this size) as
  /// v' = round(v + (colour - v) * coverage), then clears the shape.
  void composite(cv::Mat& image, Rgb colour);
  /// The current shape's coverage of pixel (col, row), in [0, 1] (for tests; committed
  /// primitives only).
  float coverage(int col, int row) const;
  /// Restricts every later primitive to rows [first_row, last_row] (clamped to the image; the
  /// whole image by default). Each row's coverage depends only on the edges that cross it, so
  /// rows inside the window come out exactly as without it; rows outside are not touched.
  void set_row_window(int first_row, int last_row);
  int first_row() const { return window_lo_; }
  int last_row() const { return window_hi_; }
  /// True when nothing is pending (every composite() leaves the raster clean).
  bool clean() const { return delta_row_hi_ < 0 && shape_row_hi_ < 0; }
  /// Drops everything pending (after an interrupted shape).
  void clear();

 private:
  void add_edge(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double sign);
  void add_band(int row, double x_left, double x_right, double height);
  void accumulate(int row, int cell, double value);
  void composite_pending(cv::Mat& image, int channels, const float* target);

  int width_;
  int height_;
  int stride_;                            // width + 1: the last cell takes differences past the edge
  std::vector<float> delta_;              // per-primitive coverage differences along each row
  std::vector<float> shape_;              // the shape's coverage (max over its primitives)
  std::vector<int> delta_lo_, delta_hi_;  // touched cell span per row (primitive)
  std::vector<int> shape_lo_, shape_hi_;  // touched cell span per row (shape)
  int delta_row_lo_, delta_row_hi_;
  int shape_row_lo_, shape_row_hi_;
  int window_lo_, window_hi_;  // rows drawn (set_row_window)
};

}  // namespace tbv
