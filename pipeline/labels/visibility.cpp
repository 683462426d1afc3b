#include "labels/visibility.h"

#include <algorithm>
#include <cmath>

namespace tbv {

Polyline2 visibility_samples_xy(const ChangeEvent& event, double spacing_m) {
  if (!event.has_geometry || !(spacing_m > 0.0)) return {};
  Polyline2 path = event.is_crosswalk() ? event.polygon : event.lane_polyline();
  if (event.is_crosswalk()) path.push_back(path.front());  // close the ring (§9.3 step 1)
  const double length = polyline_length(path);
  // floor(length / spacing) + 1 evenly spread points (§9.3 step 2). Absurd geometry (longer
  // than kMaxSamples * spacing, i.e. 100 km at 0.1 m) is sampled more coarsely instead of
  // overflowing the count.
  constexpr double kMaxSamples = 1e6;
  const double wanted = std::floor(length / spacing_m) + 1.0;
  const int count = static_cast<int>(std::isfinite(wanted) ? std::min(wanted, kMaxSamples) : kMaxSamples);
  return resample_by_arc_length(path, count);
}

Polyline3 visibility_samples_city(const ChangeEvent& event, const SE3& city_SE3_ego,
                                  const VisibilityOptions& options) {
  const double ego_height = city_SE3_ego.translation().z();
  Polyline3 samples;
  for (const Eigen::Vector2d& xy : visibility_samples_xy(event, options.spacing_m)) {
    double z = options.ground != nullptr ? options.ground->height_at(xy.x(), xy.y()) : ego_height;
    if (!std::isfinite(z)) z = ego_height;  // unknown raster cell: flat ground under the car
    samples.emplace_back(xy.x(), xy.y(), z);
  }
  return samples;
}

bool event_visible(const ChangeEvent& event, const SE3& city_SE3_ego, const PinholeCamera& camera,
                   const VisibilityOptions& options) {
  const SE3 camera_SE3_city = camera.camera_SE3_ego() * city_SE3_ego.inverse();
  for (const Eigen::Vector3d& city_point : visibility_samples_city(event, city_SE3_ego, options)) {
    const Eigen::Vector3d cam_point = camera_SE3_city * city_point;
    const ImagePoint projected = camera.project_camera(cam_point);
    if (!camera.is_valid(projected)) continue;
    if (!options.depth_test || options.depth_test(cam_point, projected.u, projected.v)) return true;
  }
  return false;
}

}  // namespace tbv
