#include "render/bev_canvas.h"

#include <cmath>

#include "core/error.h"

namespace tbv {
namespace {

constexpr int kMaxCanvasPx = 32768;

double centre_index_of(double ego, double resolution, CentreRule rule) {
  if (rule == CentreRule::ReferenceTruncated) {
    // trunc(e) is a whole metre; snap its index to the integer it denotes when r divides 1 m,
    // so 5172 / 0.02 does not become 258600.00000000003.
    const double index = std::trunc(ego) / resolution;
    const double nearest = std::round(index);
    return std::abs(index - nearest) < 1e-6 ? nearest : index;
  }
  return std::round(ego / resolution);
}

}  // namespace

BevCanvas::BevCanvas(const Eigen::Vector2d& ego_xy, const BevCanvasSpec& spec)
    : resolution_(spec.resolution_m_per_px), half_px_(0), centre_index_(Eigen::Vector2d::Zero()) {
  TBV_CHECK(std::isfinite(resolution_) && resolution_ > 0.0, "bev canvas",
            "resolution {} m/px is not positive", resolution_);
  TBV_CHECK(std::isfinite(spec.half_extent_m) && spec.half_extent_m > 0.0, "bev canvas",
            "half extent {} m is not positive", spec.half_extent_m);
  TBV_CHECK(std::isfinite(ego_xy.x()) && std::isfinite(ego_xy.y()), "bev canvas",
            "ego position ({}, {}) is not finite", ego_xy.x(), ego_xy.y());
  const double half_px = std::round(spec.half_extent_m / resolution_);
  TBV_CHECK(2.0 * half_px + 1.0 <= kMaxCanvasPx, "bev canvas", "{} m at {} m/px gives a canvas over {} px",
            spec.half_extent_m, resolution_, kMaxCanvasPx);
  half_px_ = static_cast<int>(half_px);
  centre_index_ = {centre_index_of(ego_xy.x(), resolution_, spec.centre_rule),
                   centre_index_of(ego_xy.y(), resolution_, spec.centre_rule)};
}

Eigen::Vector2d BevCanvas::centre() const {
  return centre_index_ * resolution_;
}

// Computed as (x / r - centre_index) so that two canvases on the same lattice map one city point
// to positions differing by an exact integer: x / r is the same double for both.
Eigen::Vector2d BevCanvas::city_to_pixel(const Eigen::Vector2d& city) const {
  const double col = (city.x() / resolution_ - centre_index_.x()) + half_px_;
  const double row = half_px_ - (city.y() / resolution_ - centre_index_.y());
  return {col, row};
}

Eigen::Vector2d BevCanvas::pixel_to_city(const Eigen::Vector2d& pixel) const {
  const double x = (centre_index_.x() + (pixel.x() - half_px_)) * resolution_;
  const double y = (centre_index_.y() - (pixel.y() - half_px_)) * resolution_;
  return {x, y};
}

Eigen::Vector2d BevCanvas::pixel_centre_to_city(int col, int row) const {
  return pixel_to_city(Eigen::Vector2d(col, row));
}

bool BevCanvas::contains_pixel(const Eigen::Vector2d& pixel) const {
  const double upper = size_px() - 0.5;
  return pixel.x() >= -0.5 && pixel.x() < upper && pixel.y() >= -0.5 && pixel.y() < upper;
}

cv::Point BevCanvas::pixel_index(const Eigen::Vector2d& pixel) {
  return {static_cast<int>(std::floor(pixel.x() + 0.5)), static_cast<int>(std::floor(pixel.y() + 0.5))};
}

cv::Point BevCanvas::to_fixed(const Eigen::Vector2d& pixel, int shift) {
  const double scale = std::ldexp(1.0, shift);
  return {static_cast<int>(std::lround(pixel.x() * scale)), static_cast<int>(std::lround(pixel.y() * scale))};
}

}  // namespace tbv
