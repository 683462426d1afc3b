#pragma once
// The ground mesh as one camera sees it, rasterised: for every pixel centre, the nearest
// triangle along the pixel's ray (either face) with its distance. This answers what a ray cast
// through every pixel centre asks (nearest hit in (tnear, tfar], docs/stages/ortho.md,
// "Intersection") for a whole image at once, at the cost of scan conversion instead of a BVH
// traversal per ray.
//
// Coverage is tested in the camera frame without projecting or clipping: the ray d = (x, y, 1)
// of a pixel (x, y its normalised image coordinates) meets triangle (a, b, c) in FRONT of the
// camera iff d.(a x b), d.(b x c) and d.(c x a) all have the sign of a.(b x c) (d is then a
// non-negative combination of a, b and c). A triangle reaching behind the camera needs no
// special case. Each edge's cross product is formed from its two vertices in index order, and
// every value is evaluated by one expression (edge_value), so two triangles sharing an edge get
// bit-identical values of opposite sign: a pixel centre on the edge is covered by both (the depth
// test then picks one), never by neither. The file is built with -ffp-contract=off so that no
// fused multiply-add makes one evaluation of that expression differ from another.
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"
#include "geometry/triangle_mesh.h"

namespace tbv {

/// One triangle that may be seen in the image.
struct ViewTriangle {
  std::uint32_t prim = 0;  // index in the mesh
  // Coverage: the pixel ray d is covered iff edge_value(edge[k], x, y) >= 0 for k = 0, 1, 2.
  std::array<Eigen::Vector3d, 3> edge;
  Eigen::Vector3d normal;  // (b - a) x (c - a) in the camera frame: the winding (up) normal, not unit
  double inverse_normal_norm = 0.0;  // 1 / |normal|
  double plane = 0.0;       // normal . a: along d = (x, y, 1) the surface is at t = plane / (normal . d)
  int row0 = 0, row1 = -1;  // pixel rows and columns (inclusive) that can be covered
  int col0 = 0, col1 = -1;
};

/// The value of an edge's plane at the pixel ray (x, y, 1). The single place it is computed.
inline double edge_value(const Eigen::Vector3d& e, double x, double y) {
  return e.x() * x + (e.y() * y + e.z());
}

/// The nearest surface through one pixel centre.
struct PixelSurface {
  double t = std::numeric_limits<double>::infinity();  // along d = (x, y, 1), not along the unit ray
  std::int32_t triangle = -1;                          // index into MeshView::triangles(); -1 = none
};

class MeshView {
 public:
  /// The triangles of `city_mesh` that can be hit by a pixel ray of `camera` at `city_SE3_camera`
  /// within (tnear, tfar] metres of the camera centre, in the camera frame.
  MeshView(const TriangleMesh& city_mesh, const PinholeCamera& camera, const SE3& city_SE3_camera,
           double tnear, double tfar);

  const std::vector<ViewTriangle>& triangles() const { return triangles_; }
  int width() const { return width_; }
  int height() const { return height_; }
  /// Normalised image coordinates of pixel centres: x of column `col`, y of row `row`.
  double x(int col) const { return xs_[static_cast<std::size_t>(col)]; }
  double y(int row) const { return ys_[static_cast<std::size_t>(row)]; }

  /// The nearest surface (either face, t in (tnear, tfar]) through each pixel centre of rows
  /// [row0, row1), row-major into `out` ((row1 - row0) * width() entries). On equal distances the
  /// triangle listed first wins, so the result does not depend on how rows are split.
  void nearest_surfaces(int row0, int row1, PixelSurface* out) const;

 private:
  void add_triangle(std::uint32_t prim, const std::array<std::uint32_t, 3>& index,
                    const std::vector<Eigen::Vector3d>& cam, const PinholeCamera& camera,
                    std::vector<ViewTriangle>& out) const;
  void scan_row(const ViewTriangle& tri, std::int32_t index, int row, PixelSurface* out_row) const;

  int width_ = 0, height_ = 0;
  double tnear_ = 0.0, tfar_ = 0.0;
  double fx_ = 1.0, cx_ = 0.0;
  double near_z_ = 0.0;  // a point nearer the image plane than this is within tnear of the camera
  std::vector<double> xs_, ys_;
  std::vector<ViewTriangle> triangles_;
};

}  // namespace tbv
