#pragma once
// Screen-space rasterization of camera-frame triangles with a per-pixel depth test.
//  * A triangle (camera frame, metres) is first clipped against the near plane z = z_near
//    (Sutherland-Hodgman on the plane, so geometry partly behind the camera keeps exactly its
//    visible part and nothing wraps around), then projected with the pinhole K.
//  * Coverage: a pixel is covered when its centre (integer K coordinates, geometry/pinhole_camera.h)
//    lies inside the projected triangle; ties on an edge go by the top-left rule, so triangles
//    sharing an edge never both cover (and never both miss) a pixel on it.
//  * Depth: 1/z is affine in screen space, so z at a pixel centre is the reciprocal of the
//    barycentric blend of the vertices' 1/z (perspective-correct); the range is z times the
//    length of the pixel's (x/z, y/z, 1) ray.
//  * A covered pixel is painted only if the OcclusionTest accepts (z, range).
// Painting is in call order (painter's algorithm, as the reference's layers); no state but the
// image, so the result depends only on the calls.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <array>
#include <vector>

#include "egoview/depth_map.h"
#include "geometry/pinhole_camera.h"
#include "render/lane_mark_style.h"

namespace tbv {

using CameraTriangle = std::array<Eigen::Vector3d, 3>;

/// The part of a triangle with z >= z_near: 0, 3 or 4 vertices (a convex polygon, in order).
std::vector<Eigen::Vector3d> clip_to_near_plane(const CameraTriangle& triangle, double z_near);

/// One entity's triangles clipped to the near plane and projected: (u, v, z) per vertex of each
/// fan triangle, the entity's d_max (largest clipped vertex range) and the pixels it can cover.
struct ProjectedEntity {
  std::vector<std::array<Eigen::Vector3d, 3>> uvz;
  double d_max = 0.0;
  cv::Rect bounds;  // every pixel painting could touch; empty when none
};

class EgoCanvas {
 public:
  EgoCanvas(const PinholeCamera& camera, double z_near, OcclusionTest occlusion);

  /// Paints a set of camera-frame triangles (one entity: d_max is their largest vertex range
  /// after clipping) in `colour`. Returns the number of pixels painted.
  long fill(const std::vector<CameraTriangle>& triangles, Rgb colour) {
    return paint(project(triangles), colour);
  }
  /// The two halves of fill: clipping + projection, then the pixel loop.
  ProjectedEntity project(const std::vector<CameraTriangle>& triangles) const;
  long paint(const ProjectedEntity& entity, Rgb colour);
  /// paint() of each entity in order, done band of rows by band: every pixel sees the same
  /// triangles in the same order, so the image is the same, while the rows of the depth map and
  /// of the image that a band touches stay in cache (painting entity by entity, each triangle's
  /// few rows missed it: the depth map is 12 MB at 1550 x 2048). Returns each entity's painted
  /// pixels.
  std::vector<long> paint_all(const std::vector<const ProjectedEntity*>& entities,
                              const std::vector<Rgb>& colours);
  /// Restricts painting to `rect` (default: the whole image). A pixel inside gets exactly the
  /// value unrestricted painting gives it: the per-row spans and depths are computed as without
  /// the restriction, only the writes are limited.
  void set_scissor(const cv::Rect& rect) { scissor_ = rect & cv::Rect(0, 0, image_.cols, image_.rows); }

  const cv::Mat& image() const { return image_; }  // CV_8UC3 RGB, black background
  cv::Mat& image() { return image_; }
  const PinholeCamera& camera() const { return camera_; }

 private:
  long fill_projected(const std::array<Eigen::Vector3d, 3>& uvz, double d_max, Rgb colour);

  PinholeCamera camera_;
  double z_near_;
  OcclusionTest occlusion_;
  cv::Mat image_;
  cv::Rect scissor_;
  std::vector<double> ray_x_;  // (col - cx) / fx per column: one division per column, not per pixel
};

}  // namespace tbv
