#include "render/coverage_raster.h"

#include <algorithm>
#include <climits>
#include <cmath>

#include "core/error.h"

namespace tbv {
namespace {

// Coverage below this is treated as none, above 1 - this as full (float rounding of the
// running sums stays far below it).
constexpr float kCoverageEpsilon = 1e-4f;

// The integral of clamp(t, 0, 1) from -inf to t.
double ramp_integral(double t) {
  if (t <= 0.0) return 0.0;
  if (t <= 1.0) return 0.5 * t * t;
  return t - 0.5;
}

// Mean of clamp(k + 1 - x, 0, 1) for x uniform in [x_left, x_right]: the fraction of cell k
// (u in [k, k + 1)) lying right of an edge piece that runs from x_left to x_right within one
// row band. This is what the band's winding contributes to cell k.
double right_fraction(int k, double x_left, double x_right) {
  const double edge = k + 1.0;
  const double span = x_right - x_left;
  if (span < 1e-9) return std::clamp(edge - 0.5 * (x_left + x_right), 0.0, 1.0);
  return (ramp_integral(edge - x_left) - ramp_integral(edge - x_right)) / span;
}

}  // namespace

CoverageRaster::CoverageRaster(int width, int height)
    : width_(width),
      height_(height),
      stride_(width + 1),
      delta_(static_cast<std::size_t>(stride_) * static_cast<std::size_t>(std::max(height, 0)), 0.0f),
      shape_(delta_.size(), 0.0f),
      delta_lo_(static_cast<std::size_t>(std::max(height, 0)), INT_MAX),
      delta_hi_(delta_lo_.size(), -1),
      shape_lo_(delta_lo_.size(), INT_MAX),
      shape_hi_(delta_lo_.size(), -1),
      delta_row_lo_(INT_MAX),
      delta_row_hi_(-1),
      shape_row_lo_(INT_MAX),
      shape_row_hi_(-1),
      window_lo_(0),
      window_hi_(height - 1) {
  TBV_CHECK(width > 0 && height > 0, "coverage raster", "size {}x{} is empty", width, height);
}

void CoverageRaster::accumulate(int row, int cell, double value) {
  // Differences left of the image still shift every cell's running sum: fold them into cell 0.
  cell = std::clamp(cell, 0, width_);
  const auto r = static_cast<std::size_t>(row);
  delta_[r * static_cast<std::size_t>(stride_) + static_cast<std::size_t>(cell)] += static_cast<float>(value);
  delta_lo_[r] = std::min(delta_lo_[r], cell);
  delta_hi_[r] = std::max(delta_hi_[r], cell);
  delta_row_lo_ = std::min(delta_row_lo_, row);
  delta_row_hi_ = std::max(delta_row_hi_, row);
}

void CoverageRaster::add_band(int row, double x_left, double x_right, double height) {
  const int first = static_cast<int>(std::floor(x_left));
  const int last = static_cast<int>(std::floor(x_right)) + 1;  // fully right of the piece
  double previous = 0.0;
  for (int k = first; k <= last; ++k) {
    const double fraction = k == last ? 1.0 : right_fraction(k, x_left, x_right);
    accumulate(row, k, height * (fraction - previous));
    previous = fraction;
    if (k >= width_) break;  // cells past the image never matter
  }
}

void CoverageRaster::add_edge(const Eigen::Vector2d& a_px, const Eigen::Vector2d& b_px, double sign) {
  // Cell space: pixel (c, r) covers u in [c, c + 1), v in [r, r + 1).
  const Eigen::Vector2d a = a_px + Eigen::Vector2d(0.5, 0.5);
  const Eigen::Vector2d b = b_px + Eigen::Vector2d(0.5, 0.5);
  if (a.y() == b.y()) return;  // horizontal edges add no winding
  const double direction = a.y() < b.y() ? sign : -sign;
  const Eigen::Vector2d& top = a.y() < b.y() ? a : b;
  const Eigen::Vector2d& bottom = a.y() < b.y() ? b : a;
  const double dx_dy = (bottom.x() - top.x()) / (bottom.y() - top.y());
  const int row_first = std::max(window_lo_, static_cast<int>(std::floor(top.y())));
  const int row_last = std::min(window_hi_, static_cast<int>(std::ceil(bottom.y())) - 1);
  for (int row = row_first; row <= row_last; ++row) {
    const double y0 = std::max(top.y(), static_cast<double>(row));
    const double y1 = std::min(bottom.y(), row + 1.0);
    if (!(y1 > y0)) continue;
    const double x0 = top.x() + (y0 - top.y()) * dx_dy;
    const double x1 = top.x() + (y1 - top.y()) * dx_dy;
    add_band(row, std::min(x0, x1), std::max(x0, x1), direction * (y1 - y0));
  }
}

void CoverageRaster::add_ring(const Polyline2& ring) {
  if (ring.size() < 3) return;
  // Orient every ring the same way so that overlapping and abutting rings add up, never cancel.
  double twice_area = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const auto& p = ring[i];
    const auto& q = ring[(i + 1) % ring.size()];
    twice_area += p.x() * q.y() - q.x() * p.y();
  }
  if (twice_area == 0.0) return;
  const double sign = twice_area > 0.0 ? 1.0 : -1.0;
  for (std::size_t i = 0; i < ring.size(); ++i) add_edge(ring[i], ring[(i + 1) % ring.size()], sign);
}

// Running sums turn the differences into the pending coverage; the shape keeps the max.
void CoverageRaster::commit_max() {
  for (int row = delta_row_lo_; row <= delta_row_hi_; ++row) {
    const auto r = static_cast<std::size_t>(row);
    if (delta_hi_[r] < 0) continue;
    float* delta = &delta_[r * static_cast<std::size_t>(stride_)];
    float* shape = &shape_[r * static_cast<std::size_t>(stride_)];
    float sum = 0.0f;
    const int hi = std::min(delta_hi_[r], width_ - 1);
    for (int k = delta_lo_[r]; k <= hi; ++k) {
      sum += delta[k];
      delta[k] = 0.0f;
      const float c = std::min(std::abs(sum), 1.0f);
      if (c > shape[k]) shape[k] = c;
    }
    delta[width_] = 0.0f;
    shape_lo_[r] = std::min(shape_lo_[r], delta_lo_[r]);
    shape_hi_[r] = std::max(shape_hi_[r], hi);
    delta_lo_[r] = INT_MAX;
    delta_hi_[r] = -1;
  }
  if (delta_row_hi_ >= 0) {
    shape_row_lo_ = std::min(shape_row_lo_, delta_row_lo_);
    shape_row_hi_ = std::max(shape_row_hi_, delta_row_hi_);
  }
  delta_row_lo_ = INT_MAX;
  delta_row_hi_ = -1;
}

void CoverageRaster::set_row_window(int first_row, int last_row) {
  window_lo_ = std::clamp(first_row, 0, height_ - 1);
  window_hi_ = std::clamp(last_row, window_lo_ - 1, height_ - 1);
}

float CoverageRaster::coverage(int col, int row) const {
  if (col < 0 || col >= width_ || row < 0 || row >= height_) return 0.0f;
  return shape_[static_cast<std::size_t>(row) * static_cast<std::size_t>(stride_) +
                static_cast<std::size_t>(col)];
}

namespace {

// v' = round(v + (colour - v) * c) for one pixel of `channels` bytes.
inline void blend(std::uint8_t* px, int channels, const float* target, float c) {
  channels = std::min(channels, 3);
  if (c < kCoverageEpsilon) return;
  if (c > 1.0f - kCoverageEpsilon) {
    for (int ch = 0; ch < channels; ++ch) px[ch] = static_cast<std::uint8_t>(target[ch]);
    return;
  }
  for (int ch = 0; ch < channels; ++ch)
    px[ch] = static_cast<std::uint8_t>(std::lround(px[ch] + (target[ch] - px[ch]) * c));
}

}  // namespace

void CoverageRaster::composite(cv::Mat& image, Rgb colour) {
  TBV_CHECK(
      image.rows == height_ && image.cols == width_ && (image.type() == CV_8UC3 || image.type() == CV_8UC1),
      "coverage raster", "image must be CV_8UC3 or CV_8UC1 of {}x{}", width_, height_);
  const int channels = image.channels();
  const float target[3] = {static_cast<float>(colour.r), static_cast<float>(colour.g),
                           static_cast<float>(colour.b)};
  if (shape_row_hi_ < 0) {
    composite_pending(image, channels, target);  // one primitive only: skip the max buffer
    return;
  }
  commit_max();
  for (int row = shape_row_lo_; row <= shape_row_hi_; ++row) {
    const auto r = static_cast<std::size_t>(row);
    if (shape_hi_[r] < 0) continue;
    float* shape = &shape_[r * static_cast<std::size_t>(stride_)];
    std::uint8_t* pixels = image.ptr<std::uint8_t>(row);
    for (int k = shape_lo_[r]; k <= shape_hi_[r]; ++k) {
      blend(pixels + static_cast<std::size_t>(k) * static_cast<std::size_t>(channels), channels, target,
            shape[k]);
      shape[k] = 0.0f;
    }
    shape_lo_[r] = INT_MAX;
    shape_hi_[r] = -1;
  }
  shape_row_lo_ = INT_MAX;
  shape_row_hi_ = -1;
}

void CoverageRaster::composite_pending(cv::Mat& image, int channels, const float* target) {
  for (int row = delta_row_lo_; row <= delta_row_hi_; ++row) {
    const auto r = static_cast<std::size_t>(row);
    if (delta_hi_[r] < 0) continue;
    float* delta = &delta_[r * static_cast<std::size_t>(stride_)];
    std::uint8_t* pixels = image.ptr<std::uint8_t>(row);
    float sum = 0.0f;
    const int hi = std::min(delta_hi_[r], width_ - 1);
    for (int k = delta_lo_[r]; k <= hi; ++k) {
      sum += delta[k];
      delta[k] = 0.0f;
      blend(pixels + static_cast<std::size_t>(k) * static_cast<std::size_t>(channels), channels, target,
            std::min(std::abs(sum), 1.0f));
    }
    delta[width_] = 0.0f;
    delta_lo_[r] = INT_MAX;
    delta_hi_[r] = -1;
  }
  delta_row_lo_ = INT_MAX;
  delta_row_hi_ = -1;
}

void CoverageRaster::clear() {
  std::fill(delta_.begin(), delta_.end(), 0.0f);
  std::fill(shape_.begin(), shape_.end(), 0.0f);
  std::fill(delta_lo_.begin(), delta_lo_.end(), INT_MAX);
  std::fill(delta_hi_.begin(), delta_hi_.end(), -1);
  std::fill(shape_lo_.begin(), shape_lo_.end(), INT_MAX);
  std::fill(shape_hi_.begin(), shape_hi_.end(), -1);
  delta_row_lo_ = shape_row_lo_ = INT_MAX;
  delta_row_hi_ = shape_row_hi_ = -1;
}

}  // namespace tbv
