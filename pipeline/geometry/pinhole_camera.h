#pragma once
// The ideal pinhole camera of AV2/TbV (zero skew, no distortion applied: the released images
// are undistorted; k1..k3 are kept only as information).
//
// Image coordinates. Two frames are used and kept apart on purpose:
//  * pixel-edge coordinates: pixel (col i, row j) covers [i, i+1) x [j, j+1), its centre is at
//    (i + 0.5, j + 0.5) and the image is [0, W) x [0, H);
//  * K coordinates (what the calibration's cx, cy and project_*() use): K coordinate =
//    pixel-edge coordinate - 0.5, so the centre of pixel (i, j) is at (i, j) exactly. This is
//    the OpenCV calibration convention, and the one the AV2 API assumes when it samples a
//    colour by rounding a projected (u, v) to the nearest integer pixel.
// So pixel_ray(i, j) passes through the centre of pixel (i, j), and pixel_containing(u, v) is
// round-half-up of (u, v). A point on the optical axis projects to (cx, cy).
#include <Eigen/Core>

#include <array>
#include <optional>
#include <string>

#include "geometry/se3.h"

namespace tbv {

/// A projection: (u, v) in K coordinates (u = column, v = row) and the depth z along the
/// optical axis (camera frame; z <= 0 means behind the camera, u and v are then meaningless).
struct ImagePoint {
  double u = 0.0;
  double v = 0.0;
  double z = 0.0;
};

struct PixelIndex {
  int col = 0;
  int row = 0;
  bool operator==(const PixelIndex&) const = default;
};

class PinholeCamera {
 public:
  PinholeCamera() = default;
  /// Throws tbv::Error(name, ...) for non-positive sizes or focal lengths, or non-finite values.
  PinholeCamera(std::string name, int width, int height, double fx, double fy, double cx, double cy,
                SE3 ego_SE3_camera, std::array<double, 3> distortion = {0.0, 0.0, 0.0});

  const std::string& name() const { return name_; }
  int width() const { return width_; }
  int height() const { return height_; }
  double fx() const { return fx_; }
  double fy() const { return fy_; }
  double cx() const { return cx_; }
  double cy() const { return cy_; }
  /// k1, k2, k3 as read from intrinsics.feather: information only, never applied.
  const std::array<double, 3>& distortion() const { return distortion_; }
  Eigen::Matrix3d K() const;
  const SE3& ego_SE3_camera() const { return ego_SE3_camera_; }
  SE3 camera_SE3_ego() const { return ego_SE3_camera_.inverse(); }

  /// Projects a point given in the camera frame / the ego frame.
  ImagePoint project_camera(const Eigen::Vector3d& p_camera) const;
  ImagePoint project_ego(const Eigen::Vector3d& p_ego) const;

  /// The AV2 validity rule: z > 0, 0 <= u < W - 1 and 0 <= v < H - 1 (the last column and row
  /// are excluded, exactly as av2 `PinholeCamera.project_ego_to_img` does).
  bool is_valid(const ImagePoint& p) const;
  /// The variant without the last-column/row exclusion: z > 0 and the pixel containing (u, v)
  /// exists, i.e. -0.5 <= u < W - 0.5 and -0.5 <= v < H - 0.5 in K coordinates.
  bool is_inside_image(const ImagePoint& p) const;
  /// The pixel whose area contains (u, v) (round half up), or nullopt when outside the image
  /// or behind the camera.
  std::optional<PixelIndex> pixel_containing(const ImagePoint& p) const;

  /// Unit direction, in the camera frame, of the ray through image point (u, v) (K coordinates,
  /// continuous); the exact inverse of project_camera up to depth.
  Eigen::Vector3d ray_camera(double u, double v) const;
  /// Unit direction, in the camera frame, of the ray through the centre of pixel (col, row).
  /// Unlike the av2 helper it uses the real principal point and the pixel centre.
  Eigen::Vector3d pixel_ray(int col, int row) const { return ray_camera(col, row); }
  /// The same ray's direction in the ego frame (origin: ego_SE3_camera().translation()).
  Eigen::Vector3d pixel_ray_ego(int col, int row) const {
    return ego_SE3_camera_.rotate(pixel_ray(col, row));
  }

  /// Yaw of the optical axis in the ego frame, radians CCW from ego +x (atan2 of the 3rd column
  /// of R_ego_cam), as av2 computes it.
  double yaw() const;
  /// 2 atan(W / (2 fx)) and 2 atan(H / (2 fy)), radians.
  double horizontal_fov() const;
  double vertical_fov() const;

  /// The camera for images resized by `factor` (0.5 for TbV's half-resolution ring cameras):
  /// W, H rounded to the nearest integer, fx, fy multiplied by factor, and
  ///   cx' = (cx + 0.5) * factor - 0.5   (likewise cy).
  /// Why: resizing scales pixel-EDGE coordinates exactly (the image [0, W) becomes
  /// [0, factor W)), and K coordinates are edge coordinates minus 0.5, so the half-pixel shift
  /// is undone before scaling and redone after. Scaling cx alone would move the principal point
  /// by (1 - factor)/2 pixels (a quarter pixel at half resolution).
  PinholeCamera scaled(double factor) const;

 private:
  std::string name_;
  int width_ = 0;
  int height_ = 0;
  double fx_ = 1.0, fy_ = 1.0, cx_ = 0.0, cy_ = 0.0;
  std::array<double, 3> distortion_{0.0, 0.0, 0.0};
  SE3 ego_SE3_camera_;
};

}  // namespace tbv
