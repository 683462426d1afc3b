#pragma once
// 2-D polygons as vertex rings (Polyline2). A ring may be open (first vertex not repeated, as
// AV2 drivable areas) or closed (first vertex repeated, as LaneSegment::polygon()); every
// function here accepts both. Orientation is free unless stated.
#include <Eigen/Core>

#include <optional>
#include <vector>

#include "geometry/polyline.h"

namespace tbv {

/// Shoelace area: positive for counter-clockwise rings, negative for clockwise.
double signed_area(const Polyline2& ring);
/// |signed_area|.
double polygon_area(const Polyline2& ring);

/// Even-odd point-in-polygon test. Points exactly on an edge may go either way.
bool point_in_polygon(const Eigen::Vector2d& p, const Polyline2& ring);

/// Convex hull (Andrew's monotone chain): counter-clockwise, open (first vertex not repeated),
/// collinear points dropped. Fewer than 3 distinct points give those points.
Polyline2 convex_hull(std::vector<Eigen::Vector2d> points);

/// Sutherland-Hodgman: `subject` clipped by the CONVEX polygon `clip` (either orientation).
/// Returns an open ring (possibly empty).
Polyline2 clip_by_convex(const Polyline2& subject, const Polyline2& clip);

/// Area of the intersection of two convex polygons.
double convex_intersection_area(const Polyline2& a, const Polyline2& b);
/// Intersection over union of two convex polygons; 0 when the union has zero area.
double convex_iou(const Polyline2& a, const Polyline2& b);

/// A crossing of segments p0->p1 and q0->q1: point = p0 + t (p1 - p0) = q0 + u (q1 - q0),
/// t and u in [0, 1].
struct SegmentIntersection {
  double t = 0.0;
  double u = 0.0;
  Eigen::Vector2d point = Eigen::Vector2d::Zero();
};
/// The single crossing point of two segments (end points included); std::nullopt if they miss,
/// are parallel or collinear (an overlap is not a single point).
std::optional<SegmentIntersection> segment_intersection(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1,
                                                        const Eigen::Vector2d& q0, const Eigen::Vector2d& q1);

/// A parameter interval [t0, t1] along a line origin + t * direction.
struct LineInterval {
  double t0 = 0.0;
  double t1 = 0.0;
  bool operator==(const LineInterval&) const = default;
};

/// The parameter intervals (sorted, disjoint, merged where they touch or overlap) where the
/// infinite line origin + t * direction lies inside the UNION of the polygons. Each polygon is
/// treated by the even-odd rule; a vertex lying on the line is counted on one side consistently
/// (half-open rule), so crossings always pair up. Edges lying on the line contribute nothing.
/// The direction need not be unit length (t is in units of |direction|); a zero direction gives
/// no intervals.
std::vector<LineInterval> intervals_inside(const std::vector<Polyline2>& polygons,
                                           const Eigen::Vector2d& origin, const Eigen::Vector2d& direction);

}  // namespace tbv
