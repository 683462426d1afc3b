#include "geometry/polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace tbv {

namespace {

template <typename Point>
double length_of(const std::vector<Point>& polyline) {
  double total = 0.0;
  for (std::size_t i = 1; i < polyline.size(); ++i) total += (polyline[i] - polyline[i - 1]).norm();
  return total;
}

template <typename Point>
std::vector<double> cumulative_of(const std::vector<Point>& polyline) {
  std::vector<double> cumulative;
  cumulative.reserve(polyline.size());
  double total = 0.0;
  for (std::size_t i = 0; i < polyline.size(); ++i) {
    if (i > 0) total += (polyline[i] - polyline[i - 1]).norm();
    cumulative.push_back(total);
  }
  return cumulative;
}

// The point at arc length `s`, found from segment `segment` onward (targets are visited in
// increasing order, so the search resumes where the previous one stopped). Zero-length segments
// are stepped over, which is what av2 achieves by removing duplicate points.
template <typename Point>
Point interpolate_at(const std::vector<Point>& polyline, const std::vector<double>& cumulative, double s,
                     std::size_t& segment) {
  const std::size_t last = polyline.size() - 1;
  while (segment + 1 < last && cumulative[segment + 1] < s) ++segment;
  const double start = cumulative[segment];
  const double step = cumulative[segment + 1] - start;
  if (step <= 0.0) return polyline[segment + 1];
  const double fraction = std::clamp((s - start) / step, 0.0, 1.0);
  return polyline[segment] + fraction * (polyline[segment + 1] - polyline[segment]);
}

template <typename Point>
std::vector<Point> resample_of(const std::vector<Point>& polyline, int n) {
  std::vector<Point> out;
  if (polyline.empty() || n < 1) return out;
  out.reserve(static_cast<std::size_t>(n));
  const std::vector<double> cumulative = cumulative_of(polyline);
  const double total = cumulative.back();
  if (polyline.size() == 1 || !(total > 0.0)) {
    out.assign(static_cast<std::size_t>(n), polyline.front());
    return out;
  }
  std::size_t segment = 0;
  for (int i = 0; i < n; ++i) {
    if (i == 0) {
      out.push_back(polyline.front());
    } else if (i == n - 1) {
      out.push_back(polyline.back());  // exact end, no rounding drift
    } else {
      const double s = total * static_cast<double>(i) / static_cast<double>(n - 1);
      out.push_back(interpolate_at(polyline, cumulative, s, segment));
    }
  }
  return out;
}

template <typename Point>
std::vector<Point> densify_of(const std::vector<Point>& polyline, double spacing) {
  if (!(spacing > 0.0) || polyline.size() < 2) return polyline;
  std::vector<Point> out;
  out.push_back(polyline.front());
  for (std::size_t i = 1; i < polyline.size(); ++i) {
    const Point& a = polyline[i - 1];
    const Point& b = polyline[i];
    const double len = (b - a).norm();
    const double parts_real = std::ceil(len / spacing);
    // Guards against absurd counts from huge lengths (the caller's units are metres).
    const auto parts = static_cast<std::size_t>(std::clamp(parts_real, 1.0, 1e7));
    for (std::size_t k = 1; k < parts; ++k)
      out.push_back(a + (static_cast<double>(k) / static_cast<double>(parts)) * (b - a));
    out.push_back(b);
  }
  return out;
}

double xy_step(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (b - a).norm();
}
double xy_step(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return (b - a).head<2>().norm();
}

// The samples of resample_by_arc_length(xy of polyline, n) tested one by one without building
// them (this runs for every lane of the map for every frame). Same arithmetic as resample_of.
template <typename Point>
bool any_xy_sample_within_linf(const std::vector<Point>& polyline, const Eigen::Vector2d& centre,
                               double radius, int n) {
  if (polyline.empty() || n < 1) return false;
  const auto within = [&](double x, double y) {
    return std::max(std::abs(x - centre.x()), std::abs(y - centre.y())) < radius;
  };
  double total = 0.0;
  for (std::size_t i = 1; i < polyline.size(); ++i) total += xy_step(polyline[i - 1], polyline[i]);
  if (polyline.size() == 1 || !(total > 0.0) || n == 1)
    return within(polyline.front().x(), polyline.front().y());
  if (within(polyline.front().x(), polyline.front().y()) || within(polyline.back().x(), polyline.back().y()))
    return true;
  const std::size_t last = polyline.size() - 1;
  // `start` and `next` are the cumulative lengths at the segment's ends, summed in the same
  // order as cumulative_of so the samples match resample_by_arc_length bit for bit.
  std::size_t segment = 0;
  double start = 0.0;
  double next = xy_step(polyline[0], polyline[1]);
  for (int i = 1; i < n - 1; ++i) {
    const double s = total * static_cast<double>(i) / static_cast<double>(n - 1);
    while (segment + 1 < last && next < s) {
      ++segment;
      start = next;
      next = start + xy_step(polyline[segment], polyline[segment + 1]);
    }
    const double step = next - start;
    const Point& a = polyline[segment];
    const Point& b = polyline[segment + 1];
    double x = b.x(), y = b.y();
    if (step > 0.0) {
      const double f = std::clamp((s - start) / step, 0.0, 1.0);
      x = a.x() + f * (b.x() - a.x());
      y = a.y() + f * (b.y() - a.y());
    }
    if (within(x, y)) return true;
  }
  return false;
}

}  // namespace

Polyline2 to_xy(const Polyline3& polyline) {
  Polyline2 out;
  out.reserve(polyline.size());
  for (const auto& p : polyline) out.emplace_back(p.x(), p.y());
  return out;
}

double polyline_length(const Polyline2& polyline) {
  return length_of(polyline);
}
double polyline_length(const Polyline3& polyline) {
  return length_of(polyline);
}
std::vector<double> cumulative_lengths(const Polyline2& polyline) {
  return cumulative_of(polyline);
}
std::vector<double> cumulative_lengths(const Polyline3& polyline) {
  return cumulative_of(polyline);
}

Polyline2 resample_by_arc_length(const Polyline2& polyline, int n) {
  return resample_of(polyline, n);
}
Polyline3 resample_by_arc_length(const Polyline3& polyline, int n) {
  return resample_of(polyline, n);
}

Eigen::Vector2d point_at_arc_length(const Polyline2& polyline, double s) {
  if (polyline.size() == 1) return polyline.front();
  const std::vector<double> cumulative = cumulative_of(polyline);
  if (!(s > 0.0)) return polyline.front();
  if (s >= cumulative.back()) return polyline.back();
  std::size_t segment = 0;
  return interpolate_at(polyline, cumulative, s, segment);
}

double point_to_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                 const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  if (!(len2 > 0.0)) return (p - a).norm();
  const double t = std::clamp((p - a).dot(ab) / len2, 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

double point_to_polyline_distance(const Eigen::Vector2d& p, const Polyline2& polyline) {
  if (polyline.empty()) return std::numeric_limits<double>::infinity();
  if (polyline.size() == 1) return (p - polyline.front()).norm();
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < polyline.size(); ++i)
    best = std::min(best, point_to_segment_distance(p, polyline[i - 1], polyline[i]));
  return best;
}

double point_to_ring_distance(const Eigen::Vector2d& p, const Polyline2& ring) {
  double best = point_to_polyline_distance(p, ring);
  if (ring.size() >= 2) best = std::min(best, point_to_segment_distance(p, ring.back(), ring.front()));
  return best;
}

double linf_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return std::max(std::abs(a.x() - b.x()), std::abs(a.y() - b.y()));
}

bool any_sample_within_linf(const Polyline2& polyline, const Eigen::Vector2d& centre, double radius,
                            int n_samples) {
  return any_xy_sample_within_linf(polyline, centre, radius, n_samples);
}

bool any_sample_within_linf(const Polyline3& polyline, const Eigen::Vector2d& centre, double radius,
                            int n_samples) {
  return any_xy_sample_within_linf(polyline, centre, radius, n_samples);
}

std::vector<Eigen::Vector2d> vertex_tangents(const Polyline2& polyline) {
  const std::size_t n = polyline.size();
  std::vector<Eigen::Vector2d> tangents(n, Eigen::Vector2d::Zero());
  if (n < 2) return tangents;
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t before = i == 0 ? 0 : i - 1;
    const std::size_t after = i + 1 == n ? n - 1 : i + 1;
    const Eigen::Vector2d d = polyline[after] - polyline[before];
    const double norm = d.norm();
    if (norm > 0.0) tangents[i] = d / norm;
  }
  return tangents;
}

std::vector<Eigen::Vector2d> vertex_normals(const Polyline2& polyline) {
  std::vector<Eigen::Vector2d> normals = vertex_tangents(polyline);
  for (auto& v : normals) v = left_perpendicular(v);
  return normals;
}

Polyline2 offset_polyline(const Polyline2& polyline, double offset) {
  const std::vector<Eigen::Vector2d> normals = vertex_normals(polyline);
  Polyline2 out(polyline.size());
  for (std::size_t i = 0; i < polyline.size(); ++i) out[i] = polyline[i] + offset * normals[i];
  return out;
}

Polyline3 offset_polyline(const Polyline3& polyline, double offset) {
  const std::vector<Eigen::Vector2d> normals = vertex_normals(to_xy(polyline));
  Polyline3 out(polyline.size());
  for (std::size_t i = 0; i < polyline.size(); ++i) {
    out[i] = polyline[i];
    out[i].x() += offset * normals[i].x();
    out[i].y() += offset * normals[i].y();
  }
  return out;
}

Polyline2 densify(const Polyline2& polyline, double spacing) {
  return densify_of(polyline, spacing);
}
Polyline3 densify(const Polyline3& polyline, double spacing) {
  return densify_of(polyline, spacing);
}

}  // namespace tbv
