#pragma once
// Ground geometry of the ego-view map, in city metres before any projection: polygon
// triangulation (ear clipping), convex clipping against half-planes, subdivision of triangles
// so that a projected interior follows the ground, ribbons for painted lines, and heights.
#include <Eigen/Core>

#include <array>
#include <vector>

#include "geometry/polyline.h"
#include "map/ground_raster.h"

namespace tbv {

using Triangle2 = std::array<Eigen::Vector2d, 3>;

/// Ground height at city (x, y): the raster's bilinear height, else its nearest-lower cell
/// (the AV2 lookup), else `fallback_z` (the ego origin's height: flat ground under the car).
struct GroundHeights {
  const GroundRaster* raster = nullptr;
  double fallback_z = 0.0;
  double at(double x, double y) const;
};

/// Ear-clipping triangulation of a simple polygon (open ring, or closed with the first point
/// repeated; either orientation). Consecutive duplicates and collinear vertices are dropped; a
/// self-intersecting ring still gives triangles covering it (ears are forced when none is
/// clean), never an exception.
std::vector<Triangle2> triangulate_polygon(const Polyline2& ring);

/// A convex polygon clipped to the half-plane n . p >= offset (Sutherland-Hodgman).
Polyline2 clip_half_plane(const Polyline2& convex, const Eigen::Vector2d& n, double offset);
/// A triangle clipped to an axis-aligned box, as a fan of triangles.
std::vector<Triangle2> clip_triangle_to_box(const Triangle2& t, const Eigen::Vector2d& lo,
                                            const Eigen::Vector2d& hi);

/// Splits a triangle so that no edge is longer than max_edge: each edge into ceil(len / max_edge)
/// pieces computed only from that edge (conforming: two triangles sharing an edge split it at
/// bit-identical points, so the filled mesh has no T-junction cracks), the interior as a grid of
/// n = the largest count (n = 1: the triangle itself).
std::vector<Triangle2> subdivide(const Triangle2& t, double max_edge);

/// The quad strip of a line of width `width` along `centreline` (densified to steps <= step;
/// vertices offset by +-width/2 along the vertex normals, square ends), as triangles.
std::vector<Triangle2> ribbon(const Polyline2& centreline, double width, double step);

}  // namespace tbv
