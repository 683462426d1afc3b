#include "ortho/mesh_view.h"

#include <Eigen/Geometry>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace tbv {
namespace {

/// The part of the triangle p[0..2] on the side z >= near_z: a polygon of 0, 3 or 4 vertices.
int clip_to_near_plane(const std::array<Eigen::Vector3d, 3>& p, double near_z,
                       std::array<Eigen::Vector3d, 4>& out) {
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d& a = p[static_cast<std::size_t>(k)];
    const Eigen::Vector3d& b = p[static_cast<std::size_t>((k + 1) % 3)];
    const bool a_in = a.z() >= near_z, b_in = b.z() >= near_z;
    if (a_in) out[static_cast<std::size_t>(n++)] = a;
    if (a_in != b_in) out[static_cast<std::size_t>(n++)] = a + (b - a) * ((near_z - a.z()) / (b.z() - a.z()));
  }
  return n;
}

/// Clamps a pixel coordinate bound into [lo, hi] before it becomes an int (it may be huge or inf).
int clamp_to_int(double value, int lo, int hi) {
  if (!(value > lo)) return lo;  // NaN too
  if (value >= hi) return hi;
  return static_cast<int>(value);
}

}  // namespace

MeshView::MeshView(const TriangleMesh& city_mesh, const PinholeCamera& camera, const SE3& city_SE3_camera,
                   double tnear, double tfar)
    : width_(camera.width()),
      height_(camera.height()),
      tnear_(tnear),
      tfar_(tfar),
      fx_(camera.fx()),
      cx_(camera.cx()) {
  xs_.resize(static_cast<std::size_t>(width_));
  ys_.resize(static_cast<std::size_t>(height_));
  // The same formula as the cast used before, PinholeCamera::pixel_ray: pixel centres at integers.
  const double inv_fx = 1.0 / camera.fx(), inv_fy = 1.0 / camera.fy();
  for (int col = 0; col < width_; ++col) xs_[static_cast<std::size_t>(col)] = (col - camera.cx()) * inv_fx;
  for (int row = 0; row < height_; ++row) ys_[static_cast<std::size_t>(row)] = (row - camera.cy()) * inv_fy;
  // The longest pixel ray (a corner's, per unit z): a point of the image with z < tnear / that is
  // nearer than tnear, so the part of a triangle below near_z can never be hit.
  double longest = 1.0;
  for (double x : {(-0.5 - camera.cx()) * inv_fx, (width_ - 0.5 - camera.cx()) * inv_fx})
    for (double y : {(-0.5 - camera.cy()) * inv_fy, (height_ - 0.5 - camera.cy()) * inv_fy})
      longest = std::max(longest, std::sqrt(x * x + y * y + 1.0));
  near_z_ = 0.5 * tnear / longest;

  const Eigen::Matrix3d cam_R_city = city_SE3_camera.rotation().transpose();
  const Eigen::Vector3d& centre = city_SE3_camera.translation();
  std::vector<Eigen::Vector3d> cam(city_mesh.vertices.size());
  oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, cam.size(), 4096),
                            [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
                              for (std::size_t i = range.begin(); i != range.end(); ++i)
                                cam[i] = cam_R_city * (city_mesh.vertices[i] - centre);
                            });
  // Chunks of triangles in parallel, joined in mesh order.
  constexpr std::size_t kChunk = 2048;
  const std::size_t n = city_mesh.triangles.size();
  std::vector<std::vector<ViewTriangle>> chunks((n + kChunk - 1) / kChunk);
  oneapi::tbb::parallel_for(std::size_t{0}, chunks.size(), [&](std::size_t c) {
    for (std::size_t prim = c * kChunk; prim < std::min(n, (c + 1) * kChunk); ++prim)
      add_triangle(static_cast<std::uint32_t>(prim), city_mesh.triangles[prim], cam, camera, chunks[c]);
  });
  std::size_t kept = 0;
  for (const auto& chunk : chunks) kept += chunk.size();
  triangles_.reserve(kept);
  for (const auto& chunk : chunks) triangles_.insert(triangles_.end(), chunk.begin(), chunk.end());
}

void MeshView::add_triangle(std::uint32_t prim, const std::array<std::uint32_t, 3>& index,
                            const std::vector<Eigen::Vector3d>& cam, const PinholeCamera& camera,
                            std::vector<ViewTriangle>& out) const {
  const std::array<Eigen::Vector3d, 3> p{cam[index[0]], cam[index[1]], cam[index[2]]};
  if (p[0].z() < near_z_ && p[1].z() < near_z_ && p[2].z() < near_z_) return;  // behind the camera
  // Every point of a triangle is within its longest edge of each vertex.
  const double longest_edge = std::max({(p[1] - p[0]).norm(), (p[2] - p[1]).norm(), (p[0] - p[2]).norm()});
  if (std::min({p[0].norm(), p[1].norm(), p[2].norm()}) - longest_edge > tfar_) return;
  ViewTriangle tri;
  tri.prim = prim;
  tri.normal = (p[1] - p[0]).cross(p[2] - p[0]);
  tri.plane = tri.normal.dot(p[0]);
  if (tri.plane == 0.0 || !std::isfinite(tri.plane)) return;  // its plane contains the camera centre
  tri.inverse_normal_norm = 1.0 / tri.normal.norm();
  // Image bounds of the part in front of near_z, one pixel wider for the rounding of projection.
  std::array<Eigen::Vector3d, 4> poly;
  const int corners = clip_to_near_plane(p, near_z_, poly);
  double umin = INFINITY, umax = -INFINITY, vmin = INFINITY, vmax = -INFINITY;
  for (int k = 0; k < corners; ++k) {
    const Eigen::Vector3d& q = poly[static_cast<std::size_t>(k)];
    const double u = camera.fx() * (q.x() / q.z()) + camera.cx();
    const double v = camera.fy() * (q.y() / q.z()) + camera.cy();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  tri.col0 = clamp_to_int(std::floor(umin) - 1.0, 0, width_ - 1);
  tri.col1 = clamp_to_int(std::ceil(umax) + 1.0, 0, width_ - 1);
  tri.row0 = clamp_to_int(std::floor(vmin) - 1.0, 0, height_ - 1);
  tri.row1 = clamp_to_int(std::ceil(vmax) + 1.0, 0, height_ - 1);
  if (umax < -1.0 || umin > width_ || vmax < -1.0 || vmin > height_) return;  // outside the image
  // Edge k runs from vertex k to vertex k+1; its cross product is formed in index order, then
  // negated (exactly) to give the sign of a.(b x c) inside.
  const double inside_sign = tri.plane > 0 ? 1.0 : -1.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const std::uint32_t i = index[k], j = index[(k + 1) % 3];
    const Eigen::Vector3d e = i < j ? cam[i].cross(cam[j]) : cam[j].cross(cam[i]);
    tri.edge[k] = (i < j ? inside_sign : -inside_sign) * e;
  }
  out.push_back(tri);
}

void MeshView::scan_row(const ViewTriangle& tri, std::int32_t index, int row, PixelSurface* out_row) const {
  const double y = ys_[static_cast<std::size_t>(row)];
  // The columns the three half-planes leave, from their (rounded) crossings, one pixel wider; the
  // exact test below decides each pixel.
  double lo = tri.col0, hi = tri.col1;
  for (const Eigen::Vector3d& e : tri.edge) {
    const double b = e.y() * y + e.z();
    if (e.x() == 0.0) {
      if (b < 0.0) return;
      continue;
    }
    const double col = (-b / e.x()) * fx_ + cx_;
    if (e.x() > 0.0)
      lo = std::max(lo, std::floor(col) - 1.0);
    else
      hi = std::min(hi, std::ceil(col) + 1.0);
  }
  if (!(lo <= hi)) return;
  const int c0 = static_cast<int>(lo), c1 = static_cast<int>(hi);
  for (int col = c0; col <= c1; ++col) {
    const double x = xs_[static_cast<std::size_t>(col)];
    if (edge_value(tri.edge[0], x, y) < 0.0 || edge_value(tri.edge[1], x, y) < 0.0 ||
        edge_value(tri.edge[2], x, y) < 0.0)
      continue;
    const double t = tri.plane / edge_value(tri.normal, x, y);
    PixelSurface& best = out_row[col];
    if (!(t < best.t)) continue;
    if (t <= tnear_ && t * std::sqrt(x * x + y * y + 1.0) <= tnear_) continue;
    best.t = t;
    best.triangle = index;
  }
}

void MeshView::nearest_surfaces(int row0, int row1, PixelSurface* out) const {
  std::fill(out, out + static_cast<std::ptrdiff_t>(row1 - row0) * width_, PixelSurface{});
  for (std::size_t k = 0; k < triangles_.size(); ++k) {
    const ViewTriangle& tri = triangles_[k];
    const int r0 = std::max(row0, tri.row0), r1 = std::min(row1 - 1, tri.row1);
    for (int row = r0; row <= r1; ++row)
      scan_row(tri, static_cast<std::int32_t>(k), row,
               out + static_cast<std::ptrdiff_t>(row - row0) * width_);
  }
}

}  // namespace tbv
