#include "geometry/pinhole_camera.h"

#include <cmath>

#include "core/error.h"

namespace tbv {

PinholeCamera::PinholeCamera(std::string name, int width, int height, double fx, double fy, double cx,
                             double cy, SE3 ego_SE3_camera, std::array<double, 3> distortion)
    : name_(std::move(name)),
      width_(width),
      height_(height),
      fx_(fx),
      fy_(fy),
      cx_(cx),
      cy_(cy),
      distortion_(distortion),
      ego_SE3_camera_(std::move(ego_SE3_camera)) {
  TBV_CHECK(width_ > 0 && height_ > 0, name_, "camera size {}x{} is not positive", width_, height_);
  TBV_CHECK(std::isfinite(fx_) && std::isfinite(fy_) && fx_ > 0.0 && fy_ > 0.0, name_,
            "focal lengths fx={} fy={} must be finite and positive", fx_, fy_);
  TBV_CHECK(std::isfinite(cx_) && std::isfinite(cy_), name_, "principal point ({}, {}) is not finite", cx_,
            cy_);
}

Eigen::Matrix3d PinholeCamera::K() const {
  Eigen::Matrix3d k;
  k << fx_, 0.0, cx_, 0.0, fy_, cy_, 0.0, 0.0, 1.0;
  return k;
}

ImagePoint PinholeCamera::project_camera(const Eigen::Vector3d& p) const {
  return ImagePoint{fx_ * p.x() / p.z() + cx_, fy_ * p.y() / p.z() + cy_, p.z()};
}

ImagePoint PinholeCamera::project_ego(const Eigen::Vector3d& p_ego) const {
  // p_cam = R^T (p_ego - t), written out to avoid building the inverse each call.
  const Eigen::Vector3d p_cam =
      ego_SE3_camera_.rotation().transpose() * (p_ego - ego_SE3_camera_.translation());
  return project_camera(p_cam);
}

bool PinholeCamera::is_valid(const ImagePoint& p) const {
  return p.z > 0.0 && p.u >= 0.0 && p.u < width_ - 1 && p.v >= 0.0 && p.v < height_ - 1;
}

bool PinholeCamera::is_inside_image(const ImagePoint& p) const {
  return p.z > 0.0 && p.u >= -0.5 && p.u < width_ - 0.5 && p.v >= -0.5 && p.v < height_ - 0.5;
}

std::optional<PixelIndex> PinholeCamera::pixel_containing(const ImagePoint& p) const {
  if (!is_inside_image(p)) return std::nullopt;
  return PixelIndex{static_cast<int>(std::floor(p.u + 0.5)), static_cast<int>(std::floor(p.v + 0.5))};
}

Eigen::Vector3d PinholeCamera::ray_camera(double u, double v) const {
  return Eigen::Vector3d((u - cx_) / fx_, (v - cy_) / fy_, 1.0).normalized();
}

double PinholeCamera::yaw() const {
  const Eigen::Vector3d axis = ego_SE3_camera_.rotation().col(2);
  return std::atan2(axis.y(), axis.x());
}

double PinholeCamera::horizontal_fov() const {
  return 2.0 * std::atan(width_ / (2.0 * fx_));
}
double PinholeCamera::vertical_fov() const {
  return 2.0 * std::atan(height_ / (2.0 * fy_));
}

PinholeCamera PinholeCamera::scaled(double factor) const {
  TBV_CHECK(std::isfinite(factor) && factor > 0.0, name_, "scale factor {} must be positive", factor);
  const int w = static_cast<int>(std::lround(width_ * factor));
  const int h = static_cast<int>(std::lround(height_ * factor));
  return PinholeCamera(name_, w, h, fx_ * factor, fy_ * factor, (cx_ + 0.5) * factor - 0.5,
                       (cy_ + 0.5) * factor - 0.5, ego_SE3_camera_, distortion_);
}

}  // namespace tbv
