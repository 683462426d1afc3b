#pragma once
// The per-log ground-height raster (float16 .npy at 0.3 m) and its city->raster Sim(2).
// Lookups follow the AV2 API exactly: (u, v) = Sim2(x, y); col = trunc(u), row = trunc(v)
// (C truncation toward zero, so -1 < u < 0 lands in column 0); row from y, column from x;
// outside the array or a NaN cell -> NaN ("unknown").
#include <Eigen/Core>

#include <filesystem>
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
  float cell(std::int64_t row, std::int64_t col) const;
  const std::vector<float>& heights() const { return heights_; }

  /// The API's nearest-lower-cell lookup (§5.3 of docs/log-format.md). NaN = unknown.
  double height_at(double x, double y) const;
  /// Bilinear interpolation between cell centres; NaN if any of the four cells is unknown.
  double height_bilinear(double x, double y) const;
  /// The AV2 "is ground" test: |z - h| <= 0.3 or z < h; false where h is NaN.
  bool is_ground(const Eigen::Vector3d& city_point, double threshold_m = 0.3) const;

 private:
  std::size_t rows_ = 0, cols_ = 0;
  std::vector<float> heights_;
  Sim2 sim2_;
};

}  // namespace tbv
