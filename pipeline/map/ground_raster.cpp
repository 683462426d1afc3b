#include "map/ground_raster.h"

#include <cmath>
#include <limits>
#include <optional>

#include "core/error.h"
#include "core/files.h"
#include "formats/npy.h"

namespace tbv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// C-style truncation toward zero, guarded so a huge or NaN coordinate cannot overflow int64.
std::optional<std::int64_t> truncate_index(double v) {
  if (!(std::abs(v) < 9.0e18)) return std::nullopt;
  return static_cast<std::int64_t>(v);
}

}  // namespace

GroundRaster::GroundRaster(std::size_t rows, std::size_t cols, std::vector<float> heights,
                           Sim2 city_to_raster)
    : rows_(rows), cols_(cols), heights_(std::move(heights)), sim2_(city_to_raster) {
  TBV_CHECK(rows_ == 0 || cols_ <= heights_.size() / rows_, "GroundRaster", "{} x {} cells but {} heights",
            rows_, cols_, heights_.size());
  TBV_CHECK(rows_ * cols_ == heights_.size(), "GroundRaster", "{} x {} cells but {} heights", rows_, cols_,
            heights_.size());
}

GroundRaster GroundRaster::load(const std::filesystem::path& npy_path,
                                const std::filesystem::path& sim2_path) {
  npy::Array array = npy::read_file(npy_path);
  if (array.shape.size() != 2)
    fail(npy_path.string(), "ground raster must be 2-D (rows, cols), got {} dimension(s)",
         array.shape.size());
  const Sim2 sim2 = Sim2::from_json_text(read_file(sim2_path), sim2_path.string());
  return GroundRaster(array.shape[0], array.shape[1], std::move(array.values), sim2);
}

float GroundRaster::cell(std::int64_t row, std::int64_t col) const {
  if (row < 0 || col < 0 || static_cast<std::uint64_t>(row) >= rows_ ||
      static_cast<std::uint64_t>(col) >= cols_)
    return std::numeric_limits<float>::quiet_NaN();
  return heights_[static_cast<std::size_t>(row) * cols_ + static_cast<std::size_t>(col)];
}

double GroundRaster::height_at(double x, double y) const {
  const Eigen::Vector2d uv = sim2_.apply(Eigen::Vector2d(x, y));
  const auto col = truncate_index(uv.x());
  const auto row = truncate_index(uv.y());
  if (!col || !row) return kNaN;
  return cell(*row, *col);
}

double GroundRaster::height_bilinear(double x, double y) const {
  const Eigen::Vector2d uv = sim2_.apply(Eigen::Vector2d(x, y));
  // Cell (r, c) has its centre at raster coordinate (c + 0.5, r + 0.5).
  const double cu = uv.x() - 0.5;
  const double cv = uv.y() - 0.5;
  if (!(std::abs(cu) < 9.0e18) || !(std::abs(cv) < 9.0e18)) return kNaN;
  const double c0 = std::floor(cu);
  const double r0 = std::floor(cv);
  const double fu = cu - c0;
  const double fv = cv - r0;
  const auto c = static_cast<std::int64_t>(c0);
  const auto r = static_cast<std::int64_t>(r0);
  const double h00 = cell(r, c), h01 = cell(r, c + 1), h10 = cell(r + 1, c), h11 = cell(r + 1, c + 1);
  // Any unknown neighbour (or one outside) makes the result unknown: NaN propagates.
  const double top = h00 + fu * (h01 - h00);
  const double bottom = h10 + fu * (h11 - h10);
  return top + fv * (bottom - top);
}

bool GroundRaster::is_ground(const Eigen::Vector3d& city_point, double threshold_m) const {
  const double h = height_at(city_point.x(), city_point.y());
  // Both comparisons are false for NaN, so unknown ground is never ground.
  return std::abs(city_point.z() - h) <= threshold_m || city_point.z() < h;
}

}  // namespace tbv
