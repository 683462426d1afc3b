#pragma once
// Ego-body masks: per camera a polygon (TbV defaults, docs/method.md §4.4) stored in
// configs/masks/<camera>.json in the image resolution it was drawn for:
//   {"camera": "ring_rear_left", "image_width": 2048, "image_height": 1550,
//    "polygon": [[u, v], ...]}          (u = column, v = row, pixel-index coordinates)
// and scaled by (actual width / image_width, actual height / image_height) to the image it is
// applied to (TbV's rear polygons were drawn at 2048x1550 and are used at 1024x775, x0.5).
// Rasterised with fill + 1-px outline (the reference used PIL fill and outline); 255 = ego body.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

namespace tbv {

struct EgoMaskPolygon {
  std::string camera;
  int image_width = 0;
  int image_height = 0;
  std::vector<Eigen::Vector2d> polygon;

  /// The CV_8U mask (255 inside) for an image of `size`. tbv::Error when the aspect ratio of
  /// `size` differs from the polygon's image by more than 1 %.
  cv::Mat rasterize(cv::Size size) const;
};

/// Parses one mask file; tbv::Error(path, ...) on a malformed file.
EgoMaskPolygon load_ego_mask(const std::filesystem::path& path);
/// Every <dir>/<camera>.json for the given cameras that exists (cameras without a file have no
/// mask). An empty dir gives no masks.
std::map<std::string, EgoMaskPolygon> load_ego_masks(const std::filesystem::path& dir,
                                                     const std::vector<std::string>& cameras);

}  // namespace tbv
