#include "geometry/polygon.h"

#include <algorithm>
#include <cmath>

namespace tbv {

namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

// The ring without a repeated closing vertex.
Polyline2 open_ring(const Polyline2& ring) {
  Polyline2 out = ring;
  if (out.size() >= 2 && out.front() == out.back()) out.pop_back();
  return out;
}

Polyline2 counter_clockwise(const Polyline2& ring) {
  Polyline2 out = open_ring(ring);
  if (signed_area(out) < 0.0) std::reverse(out.begin(), out.end());
  return out;
}

// The crossing parameters of the line with one polygon's edges, sorted; empty when any value
// is not finite (a NaN vertex must not reach std::sort).
std::vector<double> line_crossings(const Polyline2& ring, const Eigen::Vector2d& origin,
                                   const Eigen::Vector2d& direction) {
  std::vector<double> ts;
  const std::size_t n = ring.size();
  const double d2 = direction.squaredNorm();
  for (std::size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[(i + 1) % n];
    const double side_a = cross(direction, a - origin);
    const double side_b = cross(direction, b - origin);
    // Half-open rule: a vertex on the line counts as being on the non-positive side, so a line
    // through a vertex crosses either twice or not at all.
    if ((side_a > 0.0) == (side_b > 0.0)) continue;
    const double u = side_a / (side_a - side_b);
    const Eigen::Vector2d x = a + u * (b - a);
    const double t = (x - origin).dot(direction) / d2;
    if (!std::isfinite(t)) return {};
    ts.push_back(t);
  }
  std::sort(ts.begin(), ts.end());
  return ts;
}

}  // namespace

double signed_area(const Polyline2& ring) {
  const std::size_t n = ring.size();
  if (n < 3) return 0.0;
  double twice = 0.0;
  for (std::size_t i = 0; i < n; ++i) twice += cross(ring[i], ring[(i + 1) % n]);
  return 0.5 * twice;
}

double polygon_area(const Polyline2& ring) {
  return std::abs(signed_area(ring));
}

bool point_in_polygon(const Eigen::Vector2d& p, const Polyline2& ring) {
  bool inside = false;
  const std::size_t n = ring.size();
  for (std::size_t i = 0, j = n - 1; i < n; j = i++) {
    const Eigen::Vector2d& a = ring[i];
    const Eigen::Vector2d& b = ring[j];
    if ((a.y() > p.y()) != (b.y() > p.y())) {
      const double x_at = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
      if (p.x() < x_at) inside = !inside;
    }
  }
  return inside;
}

Polyline2 convex_hull(std::vector<Eigen::Vector2d> points) {
  const auto less = [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  };
  std::erase_if(points, [](const Eigen::Vector2d& p) { return !p.allFinite(); });
  std::sort(points.begin(), points.end(), less);
  points.erase(std::unique(points.begin(), points.end()), points.end());
  if (points.size() < 3) return points;
  Polyline2 hull(2 * points.size());
  std::size_t k = 0;
  // Lower chain left to right, then upper chain right to left; pop while not turning left.
  for (const auto& p : points) {
    while (k >= 2 && cross(hull[k - 1] - hull[k - 2], p - hull[k - 2]) <= 0.0) --k;
    hull[k++] = p;
  }
  const std::size_t lower = k + 1;
  for (std::size_t i = points.size() - 1; i-- > 0;) {
    while (k >= lower && cross(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 0.0) --k;
    hull[k++] = points[i];
  }
  hull.resize(k - 1);  // the last point repeats the first
  return hull;
}

Polyline2 clip_by_convex(const Polyline2& subject, const Polyline2& clip) {
  Polyline2 output = open_ring(subject);
  const Polyline2 window = counter_clockwise(clip);
  const std::size_t m = window.size();
  if (m < 3) return {};
  for (std::size_t i = 0; i < m && !output.empty(); ++i) {
    const Eigen::Vector2d& a = window[i];
    const Eigen::Vector2d edge = window[(i + 1) % m] - a;
    const Polyline2 input = std::move(output);
    output.clear();
    for (std::size_t j = 0; j < input.size(); ++j) {
      const Eigen::Vector2d& s = input[j];
      const Eigen::Vector2d& e = input[(j + 1) % input.size()];
      const double ds = cross(edge, s - a);
      const double de = cross(edge, e - a);
      if (ds >= 0.0) output.push_back(s);
      if ((ds >= 0.0) != (de >= 0.0)) output.push_back(s + (ds / (ds - de)) * (e - s));
    }
  }
  return output;
}

double convex_intersection_area(const Polyline2& a, const Polyline2& b) {
  return polygon_area(clip_by_convex(a, b));
}

double convex_iou(const Polyline2& a, const Polyline2& b) {
  const double inter = convex_intersection_area(a, b);
  const double uni = polygon_area(a) + polygon_area(b) - inter;
  return uni > 0.0 ? inter / uni : 0.0;
}

std::optional<SegmentIntersection> segment_intersection(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                                                        const Eigen::Vector2d& q0,
                                                        const Eigen::Vector2d& q1) {
  const Eigen::Vector2d r = p1 - p0;
  const Eigen::Vector2d s = q1 - q0;
  const double denom = cross(r, s);
  if (denom == 0.0 || !std::isfinite(denom)) return std::nullopt;
  const Eigen::Vector2d w = q0 - p0;
  const double t = cross(w, s) / denom;
  const double u = cross(w, r) / denom;
  if (!(t >= 0.0 && t <= 1.0 && u >= 0.0 && u <= 1.0)) return std::nullopt;
  return SegmentIntersection{t, u, p0 + t * r};
}

std::vector<LineInterval> intervals_inside(const std::vector<Polyline2>& polygons,
                                           const Eigen::Vector2d& origin, const Eigen::Vector2d& direction) {
  std::vector<LineInterval> pieces;
  if (!(direction.squaredNorm() > 0.0) || !origin.allFinite() || !direction.allFinite()) return pieces;
  for (const auto& polygon : polygons) {
    const std::vector<double> ts = line_crossings(polygon, origin, direction);
    for (std::size_t i = 0; i + 1 < ts.size(); i += 2)
      if (ts[i + 1] > ts[i]) pieces.push_back({ts[i], ts[i + 1]});
  }
  std::sort(pieces.begin(), pieces.end(), [](const LineInterval& a, const LineInterval& b) {
    return a.t0 < b.t0 || (a.t0 == b.t0 && a.t1 < b.t1);
  });
  std::vector<LineInterval> merged;
  for (const auto& piece : pieces) {
    if (!merged.empty() && piece.t0 <= merged.back().t1)
      merged.back().t1 = std::max(merged.back().t1, piece.t1);
    else
      merged.push_back(piece);
  }
  return merged;
}

}  // namespace tbv
