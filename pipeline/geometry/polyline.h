#pragma once
// Polylines in the city frame (metres): length, arc-length resampling (av2 `interp_arc`
// semantics: points evenly spaced in cumulative chord length, linear interpolation, zero-length
// steps skipped), distances, the l-inf "nearby" test, normals, offsets and densification.
#include <Eigen/Core>

#include <vector>

namespace tbv {

using Polyline2 = std::vector<Eigen::Vector2d>;
using Polyline3 = std::vector<Eigen::Vector3d>;

/// Drops z.
Polyline2 to_xy(const Polyline3& polyline);

/// Sum of the segment lengths (0 for fewer than 2 points). The 3-D version measures in 3-D.
double polyline_length(const Polyline2& polyline);
double polyline_length(const Polyline3& polyline);

/// Cumulative arc length at every vertex; front() == 0, back() == polyline_length.
std::vector<double> cumulative_lengths(const Polyline2& polyline);
std::vector<double> cumulative_lengths(const Polyline3& polyline);

/// n points evenly spaced by arc length from the first to the last vertex (inclusive), linear
/// between vertices. n == 1 gives the first vertex; a zero-length polyline (or a single point)
/// gives n copies of its first point; an empty polyline or n < 1 gives an empty result.
Polyline2 resample_by_arc_length(const Polyline2& polyline, int n);
Polyline3 resample_by_arc_length(const Polyline3& polyline, int n);

/// The point at arc length s (clamped to [0, length]). Precondition: polyline not empty.
Eigen::Vector2d point_at_arc_length(const Polyline2& polyline, double s);

/// 2-D Euclidean distance from p to segment [a, b] (a point if a == b).
double point_to_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                 const Eigen::Vector2d& b);
/// Smallest distance from p to any segment of the polyline (to the point if it has one vertex);
/// +infinity for an empty polyline.
double point_to_polyline_distance(const Eigen::Vector2d& p, const Polyline2& polyline);
/// As above, but the ring is closed implicitly (last -> first edge included; a ring that already
/// repeats its first point works too).
double point_to_ring_distance(const Eigen::Vector2d& p, const Polyline2& ring);

/// max(|dx|, |dy|).
double linf_distance(const Eigen::Vector2d& a, const Eigen::Vector2d& b);

/// The av2/TbV "nearby" test: resample the polyline (in 2-D, by 2-D arc length) to n_samples
/// points and report whether any lies strictly within `radius` of `centre` in the l-inf norm.
bool any_sample_within_linf(const Polyline2& polyline, const Eigen::Vector2d& centre, double radius,
                            int n_samples = 50);
/// Uses the xy of a 3-D polyline (as TbV does: boundaries are resampled on their xy).
bool any_sample_within_linf(const Polyline3& polyline, const Eigen::Vector2d& centre, double radius,
                            int n_samples = 50);

/// The direction rotated by +90 degrees (to the left): (-dy, dx).
inline Eigen::Vector2d left_perpendicular(const Eigen::Vector2d& d) {
  return {-d.y(), d.x()};
}

/// Unit tangent at each vertex by finite differences (NumPy `gradient` style: central difference
/// p[i+1] - p[i-1] inside, one-sided at the ends). A zero difference gives a zero vector.
std::vector<Eigen::Vector2d> vertex_tangents(const Polyline2& polyline);
/// Unit left normals (left_perpendicular of vertex_tangents).
std::vector<Eigen::Vector2d> vertex_normals(const Polyline2& polyline);

/// Each vertex moved by `offset` along its left normal (negative = to the right). Used to draw
/// double lines. Vertices with a degenerate tangent stay put.
Polyline2 offset_polyline(const Polyline2& polyline, double offset);
/// Shifts x, y as above (normals from the xy) and keeps z.
Polyline3 offset_polyline(const Polyline3& polyline, double offset);

/// Inserts points on every segment so that no step exceeds `spacing` (each segment split into
/// ceil(len / spacing) equal parts); original vertices are kept. spacing <= 0 returns a copy.
Polyline2 densify(const Polyline2& polyline, double spacing);
Polyline3 densify(const Polyline3& polyline, double spacing);

}  // namespace tbv
