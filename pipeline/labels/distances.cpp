#include "labels/distances.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "geometry/polygon.h"

namespace tbv {

namespace {

constexpr double kInfinity = std::numeric_limits<double>::infinity();

// f(t) = max(|g(t)|, |h(t)|) with g, h linear in t. Its breakpoints are where g = 0, h = 0,
// g = h and g = -h; f is convex, so the minimum over [0, 1] is at an end or a breakpoint.
double min_linf_on_unit_interval(const Eigen::Vector2d& offset, const Eigen::Vector2d& step) {
  const auto f = [&](double t) {
    const Eigen::Vector2d r = offset + t * step;
    return std::max(std::abs(r.x()), std::abs(r.y()));
  };
  double best = std::min(f(0.0), f(1.0));
  // Roots of a + t b for the four linear functions x, y, x - y, x + y.
  const std::array<std::pair<double, double>, 4> lines = {{
      {offset.x(), step.x()},
      {offset.y(), step.y()},
      {offset.x() - offset.y(), step.x() - step.y()},
      {offset.x() + offset.y(), step.x() + step.y()},
  }};
  for (const auto& [a, b] : lines) {
    if (b == 0.0) continue;
    const double t = -a / b;
    if (t > 0.0 && t < 1.0) best = std::min(best, f(t));
  }
  return best;
}

}  // namespace

double linf_point_to_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                      const Eigen::Vector2d& b) {
  return min_linf_on_unit_interval(a - p, b - a);
}

double linf_point_to_polyline_distance(const Eigen::Vector2d& p, const Polyline2& polyline) {
  if (polyline.empty()) return kInfinity;
  if (polyline.size() == 1) return linf_distance(p, polyline.front());
  double best = kInfinity;
  for (std::size_t i = 1; i < polyline.size(); ++i)
    best = std::min(best, linf_point_to_segment_distance(p, polyline[i - 1], polyline[i]));
  return best;
}

double linf_point_to_ring_distance(const Eigen::Vector2d& p, const Polyline2& ring) {
  double best = linf_point_to_polyline_distance(p, ring);
  if (ring.size() >= 2) best = std::min(best, linf_point_to_segment_distance(p, ring.back(), ring.front()));
  return best;
}

EventDistances event_distances(const ChangeEvent& event, const Eigen::Vector2d& ego_xy) {
  if (!event.has_geometry) return {kInfinity, kInfinity, kInfinity};
  EventDistances d;
  if (event.is_crosswalk()) {
    const bool inside = point_in_polygon(ego_xy, event.polygon);
    d.euclidean_m = point_to_ring_distance(ego_xy, event.polygon);
    d.euclidean_region_m = inside ? 0.0 : d.euclidean_m;
    d.linf_m = inside ? 0.0 : linf_point_to_ring_distance(ego_xy, event.polygon);
  } else {
    const Polyline2 polyline = event.lane_polyline();
    d.euclidean_m = point_to_polyline_distance(ego_xy, polyline);
    d.euclidean_region_m = d.euclidean_m;
    d.linf_m = linf_point_to_polyline_distance(ego_xy, polyline);
  }
  return d;
}

}  // namespace tbv
