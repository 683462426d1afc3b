#include "egoview/ego_geometry.h"

#include <algorithm>
#include <cmath>

namespace tbv {
namespace {

double cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
}

double signed_area(const Polyline2& ring) {
  double a = 0.0;
  for (std::size_t i = 0; i < ring.size(); ++i) {
    const Eigen::Vector2d& p = ring[i];
    const Eigen::Vector2d& q = ring[(i + 1) % ring.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * a;
}

/// p inside or on the counter-clockwise triangle (a, b, c).
bool in_triangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                 const Eigen::Vector2d& c) {
  return cross(a, b, p) >= 0.0 && cross(b, c, p) >= 0.0 && cross(c, a, p) >= 0.0;
}

/// The ring without the closing point, consecutive duplicates and non-finite points.
Polyline2 clean_ring(const Polyline2& ring) {
  Polyline2 out;
  out.reserve(ring.size());
  for (const Eigen::Vector2d& p : ring) {
    if (!p.allFinite()) continue;
    if (out.empty() || (p - out.back()).squaredNorm() > 1e-18) out.push_back(p);
  }
  while (out.size() > 1 && (out.front() - out.back()).squaredNorm() <= 1e-18) out.pop_back();
  return out;
}

}  // namespace

double GroundHeights::at(double x, double y) const {
  if (raster != nullptr) {
    const double h = raster->height_bilinear(x, y);
    if (std::isfinite(h)) return h;
    const double n = raster->height_at(x, y);
    if (std::isfinite(n)) return n;
  }
  return fallback_z;
}

std::vector<Triangle2> triangulate_polygon(const Polyline2& ring) {
  Polyline2 pts = clean_ring(ring);
  std::vector<Triangle2> out;
  if (pts.size() < 3) return out;
  if (signed_area(pts) < 0.0) std::reverse(pts.begin(), pts.end());
  std::vector<std::size_t> idx(pts.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::size_t k = 0;
  std::size_t failures = 0;  // consecutive vertices that were not ears
  while (idx.size() > 3) {
    const std::size_t m = idx.size();
    k %= m;
    const std::size_t i0 = idx[(k + m - 1) % m], i1 = idx[k], i2 = idx[(k + 1) % m];
    const Eigen::Vector2d &a = pts[i0], &b = pts[i1], &c = pts[i2];
    const double turn = cross(a, b, c);
    bool ear = turn > 0.0;
    if (turn == 0.0) {  // collinear: the vertex adds no area
      idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(k));
      failures = 0;
      continue;
    }
    for (std::size_t j = 0; ear && j < m; ++j) {
      const std::size_t v = idx[j];
      if (v == i0 || v == i1 || v == i2) continue;
      const Eigen::Vector2d& p = pts[v];
      if ((p - a).squaredNorm() == 0.0 || (p - b).squaredNorm() == 0.0 || (p - c).squaredNorm() == 0.0)
        continue;
      if (in_triangle(p, a, b, c)) ear = false;
    }
    // A ring with no clean ear (self-intersecting input): force the current convex-most vertex.
    if (!ear && failures >= m) {
      ear = true;
      if (turn < 0.0) {  // reflex everywhere: drop the vertex without a triangle
        idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(k));
        failures = 0;
        continue;
      }
    }
    if (ear) {
      out.push_back({a, b, c});
      idx.erase(idx.begin() + static_cast<std::ptrdiff_t>(k));
      failures = 0;
      if (k > 0) --k;
    } else {
      ++k;
      ++failures;
    }
  }
  if (cross(pts[idx[0]], pts[idx[1]], pts[idx[2]]) > 0.0)
    out.push_back({pts[idx[0]], pts[idx[1]], pts[idx[2]]});
  return out;
}

Polyline2 clip_half_plane(const Polyline2& convex, const Eigen::Vector2d& n, double offset) {
  Polyline2 out;
  for (std::size_t i = 0; i < convex.size(); ++i) {
    const Eigen::Vector2d& a = convex[i];
    const Eigen::Vector2d& b = convex[(i + 1) % convex.size()];
    const double da = n.dot(a) - offset, db = n.dot(b) - offset;
    if (da >= 0.0) out.push_back(a);
    if ((da >= 0.0) != (db >= 0.0)) out.push_back(a + (da / (da - db)) * (b - a));
  }
  return out;
}

std::vector<Triangle2> clip_triangle_to_box(const Triangle2& t, const Eigen::Vector2d& lo,
                                            const Eigen::Vector2d& hi) {
  std::vector<Triangle2> out;
  const bool contained = std::all_of(t.begin(), t.end(), [&](const Eigen::Vector2d& p) {
    return p.x() >= lo.x() && p.y() >= lo.y() && p.x() <= hi.x() && p.y() <= hi.y();
  });
  if (contained) return {t};
  Polyline2 poly(t.begin(), t.end());
  poly = clip_half_plane(poly, {1.0, 0.0}, lo.x());
  poly = clip_half_plane(poly, {-1.0, 0.0}, -hi.x());
  poly = clip_half_plane(poly, {0.0, 1.0}, lo.y());
  poly = clip_half_plane(poly, {0.0, -1.0}, -hi.y());
  for (std::size_t i = 1; i + 1 < poly.size(); ++i) out.push_back({poly[0], poly[i], poly[i + 1]});
  return out;
}

namespace {

int edge_pieces(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double max_edge) {
  const double len = (b - a).norm();
  if (!(len > max_edge) || !std::isfinite(len)) return 1;
  return static_cast<int>(std::min(4096.0, std::ceil(len / max_edge)));
}

bool lexicographic_less(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
}

/// Split point k of m on edge {a, b}, computed from the lexicographically smaller endpoint so
/// that the two triangles sharing the edge get bit-identical points (no T-junction cracks).
Eigen::Vector2d split_point(const Eigen::Vector2d& a, const Eigen::Vector2d& b, int k, int m) {
  if (k <= 0) return a;
  if (k >= m) return b;
  if (lexicographic_less(a, b)) return a + (static_cast<double>(k) / m) * (b - a);
  return b + (static_cast<double>(m - k) / m) * (a - b);
}

}  // namespace

std::vector<Triangle2> subdivide(const Triangle2& t, double max_edge) {
  // Each edge is split into its own ceil(length / max_edge) pieces (so a neighbour sharing the
  // edge splits it identically); the interior is a uniform grid of n = the largest count, and
  // grid points on an edge are snapped to that edge's own split points (degenerate triangles
  // from the snapping are dropped).
  const int m01 = edge_pieces(t[0], t[1], max_edge), m02 = edge_pieces(t[0], t[2], max_edge);
  const int m12 = edge_pieces(t[1], t[2], max_edge);
  const int n = std::max({m01, m02, m12});
  if (n == 1) return {t};
  const Eigen::Vector2d e1 = (t[1] - t[0]) / n, e2 = (t[2] - t[0]) / n;
  auto snapped = [n](int i, int m) { return static_cast<int>(std::lround(static_cast<double>(i) * m / n)); };
  auto at = [&](int i, int j) -> Eigen::Vector2d {
    if (j == 0) return split_point(t[0], t[1], snapped(i, m01), m01);
    if (i == 0) return split_point(t[0], t[2], snapped(j, m02), m02);
    if (i + j == n) return split_point(t[1], t[2], snapped(j, m12), m12);
    return t[0] + i * e1 + j * e2;
  };
  auto add = [](std::vector<Triangle2>& out, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                const Eigen::Vector2d& c) {
    if (a == b || b == c || c == a) return;
    out.push_back({a, b, c});
  };
  std::vector<Triangle2> out;
  out.reserve(static_cast<std::size_t>(n) * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i + j < n; ++i) {
      add(out, at(i, j), at(i + 1, j), at(i, j + 1));
      if (i + j + 2 <= n) add(out, at(i + 1, j), at(i + 1, j + 1), at(i, j + 1));
    }
  }
  return out;
}

std::vector<Triangle2> ribbon(const Polyline2& centreline, double width, double step) {
  const Polyline2 line = densify(clean_ring(centreline).size() < 2 ? Polyline2{} : centreline, step);
  std::vector<Triangle2> out;
  if (line.size() < 2) return out;
  const std::vector<Eigen::Vector2d> normals = vertex_normals(line);
  const double h = 0.5 * width;
  for (std::size_t i = 0; i + 1 < line.size(); ++i) {
    if ((line[i + 1] - line[i]).squaredNorm() == 0.0) continue;
    const Eigen::Vector2d l0 = line[i] + h * normals[i], r0 = line[i] - h * normals[i];
    const Eigen::Vector2d l1 = line[i + 1] + h * normals[i + 1], r1 = line[i + 1] - h * normals[i + 1];
    out.push_back({l0, r0, r1});
    out.push_back({l0, r1, l1});
  }
  return out;
}

}  // namespace tbv
