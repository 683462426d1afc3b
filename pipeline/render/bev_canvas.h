#pragma once
// The BEV canvas: the ONE city -> pixel transform of tbvgen. Everything drawn or sampled in the
// bird's-eye view (map raster, orthoimage, accuracy check, previews) goes through this class, so
// a map raster and the orthoimage of a frame are pixel-identical in geometry.
//
// Convention (docs/stages/rasterize.md, "The canvas"):
//  * resolution r (0.02 m/px), half extent H (20 m) -> h = round(H / r) = 1000 px and a square
//    image of N = 2h + 1 = 2001 px, north-up in city axes (image right = +x, image up = +y);
//  * the centre pixel (h, h) sits on the ego position SNAPPED to the global r lattice,
//    c = round(e / r) * r per axis, so all frames share one lattice of pixel centres;
//  * pixel (col, row) has its centre at x = c_x + (col - h) r, y = c_y - (row - h) r; integer
//    pixel coordinates are pixel centres (OpenCV's drawing convention) and pixel (col, row)
//    covers [col - 0.5, col + 0.5) x [row - 0.5, row + 0.5).
// The reference's map window (origin trunc(e) - 20 m, offset up to 1 m from its sensor image)
// is available as CentreRule::ReferenceTruncated for comparison only.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>

#include "core/options.h"

namespace tbv {

class Config;

/// How the ego position becomes the canvas centre.
enum class CentreRule : std::uint8_t {
  Snapped,            // c = round(e / r) * r (tbvgen default, aligned with the orthoimage)
  ReferenceTruncated  // c = trunc(e) (TbV reference map window; NOT aligned, comparison only)
};

/// The `bev:` config section plus the `rasterize.reference_window_offset` switch.
struct BevCanvasSpec {
  double resolution_m_per_px = option_default<double>("bev.resolution_m_per_px");
  double half_extent_m = option_default<double>("bev.half_extent_m");
  CentreRule centre_rule = CentreRule::Snapped;

  /// Reads bev.resolution_m_per_px, bev.half_extent_m and (if present)
  /// rasterize.reference_window_offset; validates them (tbv::Error naming the config).
  static BevCanvasSpec from_config(const Config& config);
};

class BevCanvas {
 public:
  /// A canvas centred on the ego xy `ego_xy` (city metres). Throws tbv::Error("bev canvas", ...)
  /// for a non-positive resolution or extent, a non-finite ego position or a canvas above
  /// 32768 px.
  BevCanvas(const Eigen::Vector2d& ego_xy, const BevCanvasSpec& spec = {});

  double resolution() const { return resolution_; }
  /// h: the centre pixel index (1000 for 20 m at 2 cm).
  int half_extent_px() const { return half_px_; }
  /// N = 2h + 1 (2001).
  int size_px() const { return 2 * half_px_ + 1; }
  cv::Size cv_size() const { return {size_px(), size_px()}; }
  /// The city xy of the centre pixel (the snapped ego position).
  Eigen::Vector2d centre() const;
  /// The centre as lattice indices (centre / r), exact integers for the snapped rule.
  const Eigen::Vector2d& centre_index() const { return centre_index_; }

  /// City xy -> sub-pixel (col, row); integers are pixel centres.
  Eigen::Vector2d city_to_pixel(const Eigen::Vector2d& city) const;
  /// Sub-pixel (col, row) -> city xy (exact inverse of city_to_pixel up to rounding).
  Eigen::Vector2d pixel_to_city(const Eigen::Vector2d& pixel) const;
  /// City xy of the centre of pixel (col, row).
  Eigen::Vector2d pixel_centre_to_city(int col, int row) const;

  /// True if the sub-pixel position lies in some pixel: [-0.5, N - 0.5) on both axes.
  bool contains_pixel(const Eigen::Vector2d& pixel) const;
  bool contains_city(const Eigen::Vector2d& city) const { return contains_pixel(city_to_pixel(city)); }
  /// The integer pixel covering a sub-pixel position (floor(p + 0.5)); only meaningful if
  /// contains_pixel(p).
  static cv::Point pixel_index(const Eigen::Vector2d& pixel);

  /// Fixed-point pixel coordinates for OpenCV drawing with `shift` fractional bits
  /// (round(p * 2^shift)). Precondition: |p| * 2^shift fits an int (clip first, as the
  /// rasterizer does).
  static cv::Point to_fixed(const Eigen::Vector2d& pixel, int shift);
  cv::Point city_to_fixed(const Eigen::Vector2d& city, int shift) const {
    return to_fixed(city_to_pixel(city), shift);
  }

 private:
  double resolution_;
  int half_px_;
  Eigen::Vector2d centre_index_;  // centre / resolution
};

}  // namespace tbv
