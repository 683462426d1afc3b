#pragma once
// Synthetic scenes for the ortho tests: plane meshes in city coordinates, a pinhole camera on an
// ego pose, images of known content.
#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <cmath>
#include <functional>

#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"
#include "geometry/triangle_mesh.h"
#include "ortho/ortho_renderer.h"

namespace tbv::ortho_test {

/// A city point far from the origin, so the scene's local frame matters.
inline const Eigen::Vector3d kEgo(5000.3, 2000.7, 10.0);

/// z = height(x, y) sampled on a 1 m lattice over [x0, x1] x [y0, y1], T1/T2 per cell (normals up).
inline void add_plane(TriangleMesh& mesh, double x0, double y0, double x1, double y1,
                      const std::function<double(double, double)>& height) {
  const int nx = static_cast<int>(std::lround(x1 - x0)), ny = static_cast<int>(std::lround(y1 - y0));
  const auto base = static_cast<std::uint32_t>(mesh.vertices.size());
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) mesh.vertices.emplace_back(x0 + i, y0 + j, height(x0 + i, y0 + j));
  auto id = [&](int i, int j) { return base + static_cast<std::uint32_t>(j * (nx + 1) + i); };
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      mesh.triangles.push_back({id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
    }
}

inline TriangleMesh flat_ground(double half = 30.0, double z = kEgo.z()) {
  TriangleMesh mesh;
  add_plane(mesh, std::floor(kEgo.x()) - half, std::floor(kEgo.y()) - half, std::floor(kEgo.x()) + half,
            std::floor(kEgo.y()) + half, [z](double, double) { return z; });
  return mesh;
}

/// A camera at (0, 0, height) in the ego frame looking along ego +x rotated by `yaw`, pitched
/// down by `pitch_deg`.
inline PinholeCamera make_camera(int width = 160, int height = 120, double f = 100.0, double pitch_deg = 30.0,
                                 double yaw_deg = 0.0, double mount_height = 1.5) {
  const double p = pitch_deg * M_PI / 180.0;
  const Eigen::Vector3d z(std::cos(p), 0.0, -std::sin(p));  // optical axis
  const Eigen::Vector3d x(0.0, -1.0, 0.0);                  // image right
  const Eigen::Vector3d y = z.cross(x);                     // image down
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  const Eigen::Matrix3d yaw =
      Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  // A principal point off the image centre, as in real calibrations.
  return PinholeCamera("cam", width, height, f, f, 0.5 * width - 1.7, 0.5 * height + 2.3,
                       SE3(yaw * R, Eigen::Vector3d(0.0, 0.0, mount_height)));
}

inline SE3 ego_pose(const Eigen::Vector3d& xyz = kEgo, double yaw_deg = 0.0) {
  return SE3(Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Eigen::Vector3d::UnitZ()).toRotationMatrix(), xyz);
}

inline CameraImage make_image(const PinholeCamera& camera, const SE3& pose, const cv::Mat& rgb,
                              int camera_index = 0, std::uint32_t sequence = 1) {
  CameraImage image;
  image.camera = camera;
  image.city_SE3_ego = pose;
  image.rgb = rgb;
  image.camera_index = camera_index;
  image.sequence = sequence;
  return image;
}

inline cv::Mat solid(const PinholeCamera& camera, cv::Vec3b colour) {
  return cv::Mat(camera.height(), camera.width(), CV_8UC3, cv::Scalar(colour[0], colour[1], colour[2]));
}

/// Four quadrants split at (cx, cy): red, green / blue, yellow (top-left, top-right / bottom-...).
inline cv::Vec3b quadrant_colour(const PinholeCamera& camera, double u, double v) {
  const bool right = u > camera.cx(), bottom = v > camera.cy();
  if (!bottom) return right ? cv::Vec3b(0, 255, 0) : cv::Vec3b(255, 0, 0);
  return right ? cv::Vec3b(255, 255, 0) : cv::Vec3b(0, 0, 255);
}

inline cv::Mat quadrants(const PinholeCamera& camera) {
  cv::Mat rgb(camera.height(), camera.width(), CV_8UC3);
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = 0; c < rgb.cols; ++c) rgb.at<cv::Vec3b>(r, c) = quadrant_colour(camera, c, r);
  return rgb;
}

inline BevCanvasSpec small_spec() {
  BevCanvasSpec spec;
  spec.resolution_m_per_px = 0.02;
  spec.half_extent_m = 5.0;
  return spec;
}

inline OrthoOptions options(OrthoMode mode, int hole_fill = 0) {
  OrthoOptions o;
  o.mode = mode;
  o.hole_fill_max_px = hole_fill;
  o.ground_filter = false;
  return o;
}

}  // namespace tbv::ortho_test
