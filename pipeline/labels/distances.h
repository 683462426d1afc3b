#pragma once
// Distances from a frame's 2-D ego position to a change event (docs/method.md §9.2, §10 item 12).
//
// Two rules live side by side:
//  * reference (Ref code): Euclidean distance; for a crosswalk to its BOUNDARY RING, so a point
//    inside the polygon gets its distance to the nearest edge, not 0; for a lane to the polyline.
//  * paper: "within 20 m in l-inf", i.e. the event geometry reaches into the ego-centred
//    40 m x 40 m square. We take the l-inf distance to the geometry as a region: 0 inside a
//    crosswalk polygon, else the l-inf distance to its ring; for a lane, to the polyline.
// Also reported: the Euclidean point-to-polygon distance (0 inside), the paper-consistent
// Euclidean value. All distances are +infinity for an event without geometry.
#include <Eigen/Core>

#include "geometry/polyline.h"
#include "labels/annotations.h"

namespace tbv {

/// min over the segment [a, b] of max(|dx|, |dy|) (exact: the function is convex and piecewise
/// linear in the segment parameter, so its minimum lies at an end or a breakpoint).
double linf_point_to_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                      const Eigen::Vector2d& b);
/// Smallest l-inf distance to any segment (to the point if there is one; +inf if empty).
double linf_point_to_polyline_distance(const Eigen::Vector2d& p, const Polyline2& polyline);
/// As above with the closing edge last -> first included.
double linf_point_to_ring_distance(const Eigen::Vector2d& p, const Polyline2& ring);

struct EventDistances {
  /// Reference value: crosswalk -> Euclidean distance to the boundary ring; lane -> to the polyline.
  double euclidean_m = 0.0;
  /// Euclidean distance to the geometry as a region: crosswalk -> 0 inside, else ring distance;
  /// lane -> same as euclidean_m.
  double euclidean_region_m = 0.0;
  /// l-inf distance to the geometry as a region (crosswalk: 0 inside), the paper's measure.
  double linf_m = 0.0;
};

EventDistances event_distances(const ChangeEvent& event, const Eigen::Vector2d& ego_xy);

}  // namespace tbv
