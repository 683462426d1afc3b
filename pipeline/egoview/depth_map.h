#pragma once
// A dense LiDAR depth map in one camera (docs/method.md §6.2): z_cam (metres along the optical
// axis) per pixel, NaN where the returns give no support.
//  1. splat: every point that projects validly (PinholeCamera::is_valid) writes its z into the
//     pixel containing it; the smallest z wins (z-buffer);
//  2. fill: pull-push over the splatted pixels (a pyramid of 2x2 weighted means, weights
//     saturating at 1, pushed back down with bilinear up-sampling), a fast stand-in for the
//     reference's Delaunay interpolation that is smooth between LiDAR rings;
//  3. support: only pixels inside the convex hull of the splatted pixels keep a value (as the
//     reference's griddata: sky, image borders and anything above the highest return stay NaN).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cmath>
#include <vector>

#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"

namespace tbv {

class DepthMap {
 public:
  DepthMap() = default;
  /// Builds the map from points given in the CAMERA frame.
  static DepthMap from_camera_points(const std::vector<Eigen::Vector3d>& camera_points,
                                     const PinholeCamera& camera);
  /// Points in the ego frame at the sweep time, moved to the ego frame at the image time with
  /// image_ego_SE3_sweep_ego = inv(city_SE3_ego(t_img)) * city_SE3_ego(t_sweep).
  static DepthMap from_sweep(const std::vector<Eigen::Vector3f>& sweep_ego_points,
                             const SE3& image_ego_SE3_sweep_ego, const PinholeCamera& camera);

  int width() const { return depth_.cols; }
  int height() const { return depth_.rows; }
  /// z_cam at pixel (col, row); NaN outside the support or the image.
  float at(int col, int row) const {
    if (col < 0 || row < 0 || col >= depth_.cols || row >= depth_.rows) return std::nanf("");
    return depth_.at<float>(row, col);
  }
  const cv::Mat& values() const { return depth_; }  // CV_32F, H x W
  int projected_points() const { return projected_; }
  int splatted_pixels() const { return splatted_; }
  /// Pixels with a finite depth.
  long supported_pixels() const;
  bool empty() const { return projected_ == 0; }

 private:
  cv::Mat depth_;
  int projected_ = 0;
  int splatted_ = 0;
};

/// The occlusion test of docs/method.md §6.3 per pixel: a map point at depth z and range d
/// (metres from the camera centre) drawn at pixel (col, row) is visible when
///   z <= D(col, row) + slack,  slack = slack_m * d / max(d_max, slack_min_range_m),
/// d_max being the largest range of the entity being drawn (the reference's "samples of the same
/// call"). Where D has no support the answer is `draw_without_depth`. No depth map: visible.
struct OcclusionTest {
  const DepthMap* depth = nullptr;
  double slack_m = 3.0;
  double slack_min_range_m = 30.0;
  bool draw_without_depth = false;

  bool visible(double z, double range, double d_max, int col, int row) const {
    return visible_with(
        z, [range] { return range; }, d_max, col, row);
  }
  /// The same test with the range computed only when it matters: with slack_m >= 0 (the option's
  /// floor) the slack is never negative, so z <= D already decides, exactly, without the square
  /// root and the division that the range and the slack cost. The renderer's pixel loop uses it.
  template <typename RangeFn>
  bool visible_with(double z, RangeFn range, double d_max, int col, int row) const {
    return depth == nullptr || visible_given_depth(z, range, d_max, depth->at(col, row));
  }
  /// The test with D(col, row) = d already read (a depth map is set).
  template <typename RangeFn>
  bool visible_given_depth(double z, RangeFn range, double d_max, float d) const {
    if (!std::isfinite(d)) return draw_without_depth;
    if (slack_m >= 0.0 && z <= static_cast<double>(d)) return true;
    const double slack = slack_m * range() / std::max(d_max, slack_min_range_m);
    return z <= static_cast<double>(d) + slack;
  }
};

}  // namespace tbv
