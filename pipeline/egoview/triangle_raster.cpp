#include "egoview/triangle_raster.h"

#include <algorithm>
#include <cmath>

namespace tbv {
namespace {

/// Edge function of (a -> b) at p: positive when p is to the left (counter-clockwise).
double edge(const Eigen::Vector2d& a, const Eigen::Vector2d& b, double px, double py) {
  return (b.x() - a.x()) * (py - a.y()) - (b.y() - a.y()) * (px - a.x());
}

/// Tie rule (top-left style) for an edge a -> b of a triangle oriented so that its interior has
/// positive edge functions: the edge owns the pixel centres exactly on it when it points to -v,
/// or is horizontal and points to +u. The same edge seen from the neighbouring triangle runs
/// b -> a and then does not own them, so each such pixel is covered exactly once.
bool owns_ties(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double dx = b.x() - a.x(), dy = b.y() - a.y();
  return dy < 0.0 || (dy == 0.0 && dx > 0.0);
}

bool inside(double e, bool owns) {
  return e > 0.0 || (e == 0.0 && owns);
}

}  // namespace

std::vector<Eigen::Vector3d> clip_to_near_plane(const CameraTriangle& triangle, double z_near) {
  std::vector<Eigen::Vector3d> out;
  out.reserve(4);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d& a = triangle[i];
    const Eigen::Vector3d& b = triangle[(i + 1) % 3];
    const bool a_in = a.z() >= z_near, b_in = b.z() >= z_near;
    if (a_in) out.push_back(a);
    if (a_in != b_in) {
      const double t = (z_near - a.z()) / (b.z() - a.z());
      Eigen::Vector3d p = a + t * (b - a);
      p.z() = z_near;  // exactly on the plane
      out.push_back(p);
    }
  }
  return out;
}

/// The pixel box fill_projected scans for one projected triangle (empty when it paints nothing).
cv::Rect pixel_box(const std::array<Eigen::Vector3d, 3>& uvz, int width, int height) {
  const double area = edge(uvz[0].head<2>(), uvz[1].head<2>(), uvz[2].x(), uvz[2].y());
  if (!std::isfinite(area) || area == 0.0) return {};
  const double min_u = std::min({uvz[0].x(), uvz[1].x(), uvz[2].x()}),
               max_u = std::max({uvz[0].x(), uvz[1].x(), uvz[2].x()});
  const double min_v = std::min({uvz[0].y(), uvz[1].y(), uvz[2].y()}),
               max_v = std::max({uvz[0].y(), uvz[1].y(), uvz[2].y()});
  const int c0 = static_cast<int>(std::max(0.0, std::ceil(min_u)));
  const int c1 = static_cast<int>(std::min(width - 1.0, std::floor(max_u)));
  const int r0 = static_cast<int>(std::max(0.0, std::ceil(min_v)));
  const int r1 = static_cast<int>(std::min(height - 1.0, std::floor(max_v)));
  if (c0 > c1 || r0 > r1) return {};
  return {c0, r0, c1 - c0 + 1, r1 - r0 + 1};
}

EgoCanvas::EgoCanvas(const PinholeCamera& camera, double z_near, OcclusionTest occlusion)
    : camera_(camera),
      z_near_(z_near),
      occlusion_(occlusion),
      image_(camera.height(), camera.width(), CV_8UC3, cv::Scalar(0, 0, 0)),
      scissor_(0, 0, camera.width(), camera.height()),
      ray_x_(static_cast<std::size_t>(camera.width())) {
  for (int c = 0; c < camera.width(); ++c)
    ray_x_[static_cast<std::size_t>(c)] = (c - camera.cx()) / camera.fx();
}

ProjectedEntity EgoCanvas::project(const std::vector<CameraTriangle>& triangles) const {
  // Clip everything first: d_max is over the clipped vertices of the whole entity.
  struct Clipped {
    std::array<Eigen::Vector3d, 4> v;
    int n = 0;
  };
  std::vector<Clipped> clipped;
  clipped.reserve(triangles.size());
  double d_max = 0.0;
  for (const CameraTriangle& t : triangles) {
    Clipped c;
    if (t[0].z() >= z_near_ && t[1].z() >= z_near_ && t[2].z() >= z_near_) {
      c.v = {t[0], t[1], t[2], t[2]};
      c.n = 3;
    } else {
      const std::vector<Eigen::Vector3d> poly = clip_to_near_plane(t, z_near_);
      if (poly.size() < 3) continue;
      c.n = static_cast<int>(poly.size());
      for (int i = 0; i < c.n; ++i) c.v[i] = poly[i];
    }
    for (int i = 0; i < c.n; ++i) d_max = std::max(d_max, c.v[i].squaredNorm());
    clipped.push_back(c);
  }
  ProjectedEntity out;
  out.d_max = std::sqrt(d_max);
  out.uvz.reserve(clipped.size());
  for (const Clipped& c : clipped) {
    std::array<Eigen::Vector3d, 4> uvz;
    for (int i = 0; i < c.n; ++i) {
      const ImagePoint ip = camera_.project_camera(c.v[i]);
      uvz[i] = {ip.u, ip.v, ip.z};
    }
    // The clipped polygon is convex: a fan around its first vertex.
    for (int i = 1; i + 1 < c.n; ++i) {
      out.uvz.push_back({uvz[0], uvz[i], uvz[i + 1]});
      out.bounds |= pixel_box(out.uvz.back(), camera_.width(), camera_.height());
    }
  }
  return out;
}

long EgoCanvas::paint(const ProjectedEntity& entity, Rgb colour) {
  if ((entity.bounds & scissor_).empty()) return 0;
  long painted = 0;
  for (const auto& uvz : entity.uvz) painted += fill_projected(uvz, entity.d_max, colour);
  return painted;
}

std::vector<long> EgoCanvas::paint_all(const std::vector<const ProjectedEntity*>& entities,
                                       const std::vector<Rgb>& colours) {
  constexpr int kBandRows = 32;
  const cv::Rect scissor = scissor_;
  std::vector<long> painted(entities.size(), 0);
  if (scissor.empty()) return painted;
  const int band0 = scissor.y / kBandRows, band1 = (scissor.y + scissor.height - 1) / kBandRows;
  // Each band's triangles, in painting order: (entity, triangle) indices.
  std::vector<std::vector<std::pair<std::uint32_t, std::uint32_t>>> bands(
      static_cast<std::size_t>(band1 - band0 + 1));
  for (std::size_t e = 0; e < entities.size(); ++e) {
    const ProjectedEntity& entity = *entities[e];
    if ((entity.bounds & scissor).empty()) continue;
    for (std::size_t t = 0; t < entity.uvz.size(); ++t) {
      const auto& uvz = entity.uvz[t];
      const double min_v = std::min({uvz[0].y(), uvz[1].y(), uvz[2].y()});
      const double max_v = std::max({uvz[0].y(), uvz[1].y(), uvz[2].y()});
      // The rows fill_projected would visit (none: it paints nothing, NaN included).
      const double top = std::max({0.0, std::ceil(min_v), static_cast<double>(scissor.y)});
      const double bottom = std::min(
          {camera_.height() - 1.0, std::floor(max_v), static_cast<double>(scissor.y + scissor.height - 1)});
      if (!(top <= bottom)) continue;
      for (int b = static_cast<int>(top) / kBandRows; b <= static_cast<int>(bottom) / kBandRows; ++b) {
        bands[static_cast<std::size_t>(b - band0)].emplace_back(static_cast<std::uint32_t>(e),
                                                                static_cast<std::uint32_t>(t));
      }
    }
  }
  for (int b = band0; b <= band1; ++b) {
    scissor_ = scissor & cv::Rect(0, b * kBandRows, image_.cols, kBandRows);
    for (const auto& [e, t] : bands[static_cast<std::size_t>(b - band0)])
      painted[e] += fill_projected(entities[e]->uvz[t], entities[e]->d_max, colours[e]);
  }
  scissor_ = scissor;
  return painted;
}

long EgoCanvas::fill_projected(const std::array<Eigen::Vector3d, 3>& uvz, double d_max, Rgb colour) {
  std::array<Eigen::Vector2d, 3> p = {uvz[0].head<2>(), uvz[1].head<2>(), uvz[2].head<2>()};
  std::array<double, 3> inv_z = {1.0 / uvz[0].z(), 1.0 / uvz[1].z(), 1.0 / uvz[2].z()};
  double area = edge(p[0], p[1], p[2].x(), p[2].y());
  if (!std::isfinite(area) || area == 0.0) return 0;
  // Make the interior the side where all three edge functions are positive.
  if (area < 0.0) {
    std::swap(p[1], p[2]);
    std::swap(inv_z[1], inv_z[2]);
    area = -area;
  }
  const double min_u = std::min({p[0].x(), p[1].x(), p[2].x()}),
               max_u = std::max({p[0].x(), p[1].x(), p[2].x()});
  const double min_v = std::min({p[0].y(), p[1].y(), p[2].y()}),
               max_v = std::max({p[0].y(), p[1].y(), p[2].y()});
  const int c0 = static_cast<int>(std::max(0.0, std::ceil(min_u)));
  const int c1 = static_cast<int>(std::min(camera_.width() - 1.0, std::floor(max_u)));
  const int r0 = static_cast<int>(std::max(0.0, std::ceil(min_v)));
  const int r1 = static_cast<int>(std::min(camera_.height() - 1.0, std::floor(max_v)));
  if (c0 > c1 || r0 > r1) return 0;
  // Nothing to write outside the scissor (a negative repaints the positive's calls only there).
  const int sc0 = scissor_.x, sc1 = scissor_.x + scissor_.width - 1;
  const int sr0 = std::max(r0, scissor_.y), sr1 = std::min(r1, scissor_.y + scissor_.height - 1);
  if (c1 < sc0 || c0 > sc1 || sr0 > sr1) return 0;
  // Edge i is opposite vertex i: (p[i+1] -> p[i+2]). Its function at pixel (c, r) is
  // dx (r - a.y) - dy (c - a.x), the same operations as edge(): the first product depends on the
  // row only and is computed once per row.
  struct Edge {
    double ax, ay, dx, dy;
    bool owns;
    double inverse_dy = 0.0;  // for the row bounds, which need not be exact
    double row_term = 0.0;    // dx (r - a.y) of the current row
    double at(int c) const { return row_term - dy * (c - ax); }
  };
  std::array<Edge, 3> edges{};
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d& a = p[(i + 1) % 3];
    const Eigen::Vector2d& b = p[(i + 2) % 3];
    edges[i] = {a.x(), a.y(), b.x() - a.x(), b.y() - a.y(), owns_ties(a, b)};
    edges[i].inverse_dy = 1.0 / edges[i].dy;
  }
  auto covered = [&](int c) {
    for (const Edge& e : edges)
      if (!inside(e.at(c), e.owns)) return false;
    return true;
  };
  const double fy = camera_.fy(), cy = camera_.cy();
  const bool test_depth = occlusion_.depth != nullptr;
  long painted = 0;
  // The scissor limits rows and the written columns only; spans and depths are computed over
  // the whole image so that a pixel inside gets the same value as without it.
  for (int r = sr0; r <= sr1; ++r) {
    // The covered pixels of a row form one interval: each edge function is monotonic along the
    // row (as computed, too), so each tie rule keeps a half-line. Each edge bounds the interval
    // where its function crosses zero; with a pixel of margin on each side, [lo, hi] contains it
    // for sure (the crossing's own rounding is far below a pixel).
    double lo = c0, hi = c1;
    bool empty = false;
    for (Edge& e : edges) {
      e.row_term = e.dx * (r - e.ay);
      const double crossing = (e.row_term + e.dy * e.ax) * e.inverse_dy;  // the column where it is zero
      if (e.dy < 0.0) {  // the function grows with the column: a lower bound
        lo = std::max(lo, std::floor(crossing) - 1.0);
      } else if (e.dy > 0.0) {
        hi = std::min(hi, std::ceil(crossing) + 1.0);
      } else if (!inside(e.row_term + e.dy * e.ax, e.owns)) {
        empty = true;
      }
    }
    if (empty || lo > hi) continue;
    const int lo_c = static_cast<int>(std::max<double>(lo, c0)),
              hi_c = static_cast<int>(std::min<double>(hi, c1));
    if (hi_c < sc0 || lo_c > sc1) continue;  // the row's pixels are all outside the scissor
    // Settle both ends with the exact test, starting a margin and a pixel inside the bounds,
    // where the ends usually are.
    int first = std::min(lo_c + 2, hi_c);
    if (covered(first)) {
      while (first > lo_c && covered(first - 1)) --first;
    } else {
      int c = first + 1;
      while (c <= hi_c && !covered(c)) ++c;
      if (c > hi_c) {  // the guess was past the whole interval: look before it
        c = lo_c;
        while (c < first && !covered(c)) ++c;
        if (c == first) continue;  // no covered pixel in the row
      }
      first = c;
    }
    int last = std::max(hi_c - 2, first);
    if (covered(last)) {
      while (last < hi_c && covered(last + 1)) ++last;
    } else {
      while (last > first && !covered(last)) --last;
    }
    cv::Vec3b* row = image_.ptr<cv::Vec3b>(r);
    const float* depth_row = test_depth ? occlusion_.depth->values().ptr<float>(r) : nullptr;
    const double y = (r - cy) / fy;
    const double y_term = y * y + 1.0;
    // 1/z is affine along the row: w(c) = w_first + dw (c - first).
    auto w_at = [&](int c) {
      double w = 0.0;
      for (int i = 0; i < 3; ++i) w += edges[i].at(c) * inv_z[i];
      return w / area;
    };
    const double w_first = w_at(first);
    const double dw = first < last ? (w_at(last) - w_first) / (last - first) : 0.0;
    for (int c = std::max(first, sc0); c <= std::min(last, sc1); ++c) {
      const double w = w_first + dw * (c - first);
      if (!(w > 0.0)) continue;
      if (test_depth) {
        const double z = 1.0 / w;
        const auto range = [&] {
          const double x = ray_x_[static_cast<std::size_t>(c)];
          return z * std::sqrt(x * x + y_term);
        };
        if (!occlusion_.visible_given_depth(z, range, d_max, depth_row[c])) continue;
      }
      row[c] = cv::Vec3b(colour.r, colour.g, colour.b);
      ++painted;
    }
  }
  return painted;
}

}  // namespace tbv
