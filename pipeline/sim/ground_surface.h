#pragma once
// The TRUE ground of a simulated world. Procedural worlds use an analytic height function
// (tilted plane + long wave + a crown around every road axis); real-log worlds use the log's own
// 0.3 m raster. Either way the surface handed to the ray caster is a height grid triangulated at
// 0.3 m (vertices at raster cell centres), never the pipeline's 1 m mesh.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <cstddef>
#include <vector>

#include "geometry/polyline.h"
#include "map/ground_raster.h"

namespace tbv::sim {

struct AnalyticGroundParams {
  double base_height_m = 40.0;  // h at the reference point (float16 step 3 cm here)
  Eigen::Vector2d reference_xy{1200.0, 2200.0};
  double slope_x = 0.010;         // dh/dx of the tilted plane
  double slope_y = -0.006;        // dh/dy
  double wave_amplitude_m = 0.8;  // long gentle undulation
  double wave_length_m = 170.0;
  double wave_direction_rad = 0.6;
  double crown_height_m = 0.12;      // road axes sit this much above the verges
  double crown_width_m = 8.0;        // Gaussian width of the crown
  std::vector<Polyline2> road_axes;  // the crown is relative to the nearest axis
};

void to_json(nlohmann::json& j, const AnalyticGroundParams& p);
void from_json(const nlohmann::json& j, AnalyticGroundParams& p);

class AnalyticGround {
 public:
  AnalyticGround() = default;
  explicit AnalyticGround(AnalyticGroundParams params);
  /// Ground z at city (x, y), metres.
  double height(double x, double y) const;
  /// Upward unit normal (central differences, 5 cm).
  Eigen::Vector3d normal(double x, double y) const;
  const AnalyticGroundParams& params() const { return p_; }

 private:
  double distance_to_axes(double x, double y) const;
  AnalyticGroundParams p_;
  std::vector<Eigen::Vector4d> axis_boxes_;  // xmin, ymin, xmax, ymax per road axis
};

/// A regular height grid: vertex (r, c) at city (x0 + (c + 0.5) res, y0 + (r + 0.5) res), the
/// centre of raster cell (r, c) of a raster with origin (x0, y0). NaN = no ground there.
struct HeightGrid {
  double x0 = 0, y0 = 0, res = 0.3;
  std::size_t rows = 0, cols = 0;
  std::vector<float> z;
  Eigen::Vector2d vertex_xy(std::size_t r, std::size_t c) const {
    return {x0 + (static_cast<double>(c) + 0.5) * res, y0 + (static_cast<double>(r) + 0.5) * res};
  }
  float at(std::size_t r, std::size_t c) const { return z[r * cols + c]; }
};

/// Samples the analytic ground over [x_min, x_max] x [y_min, y_max] on the 0.3 m grid whose
/// cells start at (x0, y0) (the grid is snapped so it shares its nodes with the written raster).
HeightGrid sample_analytic(const AnalyticGround& ground, double raster_x0, double raster_y0, double x_min,
                           double y_min, double x_max, double y_max, double res = 0.3);
/// The real raster as a height grid (NaN cells stay NaN and are dropped by the triangulation).
HeightGrid grid_from_raster(const GroundRaster& raster);

}  // namespace tbv::sim
