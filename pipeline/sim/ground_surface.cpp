#include "sim/ground_surface.h"

#include <nlohmann/json.hpp>
#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "core/error.h"

namespace tbv::sim {

namespace {
nlohmann::json polyline_json(const Polyline2& line) {
  nlohmann::json out = nlohmann::json::array();
  for (const auto& p : line) out.push_back({p.x(), p.y()});
  return out;
}
}  // namespace

void to_json(nlohmann::json& j, const AnalyticGroundParams& p) {
  j = nlohmann::json{{"type", "analytic"},
                     {"formula",
                      "h = base + sx*(x-x_ref) + sy*(y-y_ref) + A*sin(2*pi*((x-x_ref)*cos(dir)+"
                      "(y-y_ref)*sin(dir))/L) + crown_height*exp(-(d/crown_width)^2), d = distance "
                      "to the nearest road axis"},
                     {"base_height_m", p.base_height_m},
                     {"reference_xy", {p.reference_xy.x(), p.reference_xy.y()}},
                     {"slope_x", p.slope_x},
                     {"slope_y", p.slope_y},
                     {"wave_amplitude_m", p.wave_amplitude_m},
                     {"wave_length_m", p.wave_length_m},
                     {"wave_direction_rad", p.wave_direction_rad},
                     {"crown_height_m", p.crown_height_m},
                     {"crown_width_m", p.crown_width_m}};
  nlohmann::json axes = nlohmann::json::array();
  for (const auto& a : p.road_axes) axes.push_back(polyline_json(a));
  j["road_axes"] = axes;
}

void from_json(const nlohmann::json& j, AnalyticGroundParams& p) {
  p.base_height_m = j.at("base_height_m").get<double>();
  p.reference_xy = {j.at("reference_xy").at(0).get<double>(), j.at("reference_xy").at(1).get<double>()};
  p.slope_x = j.at("slope_x").get<double>();
  p.slope_y = j.at("slope_y").get<double>();
  p.wave_amplitude_m = j.at("wave_amplitude_m").get<double>();
  p.wave_length_m = j.at("wave_length_m").get<double>();
  p.wave_direction_rad = j.at("wave_direction_rad").get<double>();
  p.crown_height_m = j.at("crown_height_m").get<double>();
  p.crown_width_m = j.at("crown_width_m").get<double>();
  p.road_axes.clear();
  for (const auto& axis : j.at("road_axes")) {
    Polyline2 line;
    for (const auto& q : axis) line.emplace_back(q.at(0).get<double>(), q.at(1).get<double>());
    p.road_axes.push_back(std::move(line));
  }
}

AnalyticGround::AnalyticGround(AnalyticGroundParams params) : p_(std::move(params)) {
  for (const auto& axis : p_.road_axes) {
    Eigen::Vector4d box(1e300, 1e300, -1e300, -1e300);
    for (const auto& q : axis) {
      box[0] = std::min(box[0], q.x());
      box[1] = std::min(box[1], q.y());
      box[2] = std::max(box[2], q.x());
      box[3] = std::max(box[3], q.y());
    }
    axis_boxes_.push_back(box);
  }
}

// Exact distance to the nearest axis; axes whose bounding box is farther than the best so far
// are skipped (a pure speed-up, the result is the same).
double AnalyticGround::distance_to_axes(double x, double y) const {
  const Eigen::Vector2d q(x, y);
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < p_.road_axes.size(); ++i) {
    const Eigen::Vector4d& b = axis_boxes_[i];
    const double bx = std::max({b[0] - x, 0.0, x - b[2]});
    const double by = std::max({b[1] - y, 0.0, y - b[3]});
    if (std::hypot(bx, by) >= best) continue;
    best = std::min(best, point_to_polyline_distance(q, p_.road_axes[i]));
  }
  return best;
}

double AnalyticGround::height(double x, double y) const {
  const double dx = x - p_.reference_xy.x();
  const double dy = y - p_.reference_xy.y();
  double h = p_.base_height_m + p_.slope_x * dx + p_.slope_y * dy;
  const double along = dx * std::cos(p_.wave_direction_rad) + dy * std::sin(p_.wave_direction_rad);
  h += p_.wave_amplitude_m * std::sin(2.0 * M_PI * along / p_.wave_length_m);
  if (!p_.road_axes.empty() && p_.crown_width_m > 0) {
    const double d = distance_to_axes(x, y) / p_.crown_width_m;
    h += p_.crown_height_m * std::exp(-d * d);
  }
  return h;
}

Eigen::Vector3d AnalyticGround::normal(double x, double y) const {
  constexpr double e = 0.05;
  const double gx = (height(x + e, y) - height(x - e, y)) / (2 * e);
  const double gy = (height(x, y + e) - height(x, y - e)) / (2 * e);
  return Eigen::Vector3d(-gx, -gy, 1.0).normalized();
}

HeightGrid sample_analytic(const AnalyticGround& ground, double raster_x0, double raster_y0, double x_min,
                           double y_min, double x_max, double y_max, double res) {
  TBV_CHECK(x_max > x_min && y_max > y_min && res > 0, "sim ground", "empty sampling domain");
  HeightGrid g;
  g.res = res;
  // Snap the grid start to whole raster cells so grid vertices coincide with raster cell centres.
  const double c0 = std::floor((x_min - raster_x0) / res);
  const double r0 = std::floor((y_min - raster_y0) / res);
  g.x0 = raster_x0 + c0 * res;
  g.y0 = raster_y0 + r0 * res;
  g.cols = static_cast<std::size_t>(std::ceil((x_max - g.x0) / res));
  g.rows = static_cast<std::size_t>(std::ceil((y_max - g.y0) / res));
  g.z.assign(g.rows * g.cols, 0.0f);
  tbb::parallel_for(std::size_t{0}, g.rows, [&](std::size_t r) {
    for (std::size_t c = 0; c < g.cols; ++c) {
      const Eigen::Vector2d p = g.vertex_xy(r, c);
      g.z[r * g.cols + c] = static_cast<float>(ground.height(p.x(), p.y()));
    }
  });
  return g;
}

HeightGrid grid_from_raster(const GroundRaster& raster) {
  const Sim2& s = raster.city_to_raster();
  TBV_CHECK(s.rotation().isApprox(Eigen::Matrix2d::Identity()), "sim ground",
            "only axis-aligned ground rasters are supported");
  HeightGrid g;
  g.res = 1.0 / s.scale();
  const Eigen::Vector2d origin = s.apply_inverse(Eigen::Vector2d::Zero());
  g.x0 = origin.x();
  g.y0 = origin.y();
  g.rows = raster.rows();
  g.cols = raster.cols();
  g.z = raster.heights();
  return g;
}

}  // namespace tbv::sim
