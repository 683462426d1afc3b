#include "map/ground_raster.h"

#include <cmath>
#include <limits>

#include "core/error.h"
#include "core/files.h"
#include "formats/npy.h"

namespace tbv {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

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

}  // namespace tbv
