#pragma once
// The per-log ground-height raster (float16 .npy at 0.3 m) and its city->raster Sim(2).
// Lookups follow the AV2 API exactly: (u, v) = Sim2(x, y); col = trunc(u), row = trunc(v)
// (C truncation toward zero, so -1 < u < 0 lands in column 0); row from y, column from x;
// outside the array or a NaN cell -> NaN ("unknown").
#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "geometry/sim2.h"

namespace tbv {

class GroundRaster {
 public:
  GroundRaster() = default;
  GroundRaster(std::size_t rows, std::size_t cols, std::vector<float> heights, Sim2 city_to_raster);

  /// Loads `<log>/map/*_ground_height_surface____*.npy` and `*___img_Sim2_city.json`.
  static GroundRaster load(const std::filesystem::path& npy_path, const std::filesystem::path& sim2_path);

  std::size_t rows() const { return rows_; }
  std::size_t cols() const { return cols_; }
  const Sim2& city_to_raster() const { return sim2_; }
  /// Height of cell (row, col), NaN outside or unknown.
  float cell(std::int64_t row, std::int64_t col) const {
    if (row < 0 || col < 0 || static_cast<std::uint64_t>(row) >= rows_ ||
        static_cast<std::uint64_t>(col) >= cols_)
      return std::numeric_limits<float>::quiet_NaN();
    return heights_[static_cast<std::size_t>(row) * cols_ + static_cast<std::size_t>(col)];
  }
  const std::vector<float>& heights() const { return heights_; }

  /// The API's nearest-lower-cell lookup (§5.3 of docs/log-format.md). NaN = unknown.
  /// Inline with is_ground: the orthoimage asks both once per ray hit.
  double height_at(double x, double y) const {
    const Eigen::Vector2d uv = sim2_.apply(Eigen::Vector2d(x, y));
    // C truncation toward zero, guarded so a huge or NaN coordinate cannot overflow int64.
    if (!(std::abs(uv.x()) < 9.0e18) || !(std::abs(uv.y()) < 9.0e18))
      return std::numeric_limits<double>::quiet_NaN();
    return cell(static_cast<std::int64_t>(uv.y()), static_cast<std::int64_t>(uv.x()));
  }
  /// Bilinear interpolation between cell centres; NaN if any of the four cells is unknown.
  double height_bilinear(double x, double y) const;
  /// The AV2 "is ground" test: |z - h| <= 0.3 or z < h; false where h is NaN.
  bool is_ground(const Eigen::Vector3d& city_point, double threshold_m = 0.3) const {
    const double h = height_at(city_point.x(), city_point.y());
    // Both comparisons are false for NaN, so unknown ground is never ground.
    return std::abs(city_point.z() - h) <= threshold_m || city_point.z() < h;
  }

 private:
  std::size_t rows_ = 0, cols_ = 0;
  std::vector<float> heights_;
  Sim2 sim2_;
};

}  // namespace tbv
