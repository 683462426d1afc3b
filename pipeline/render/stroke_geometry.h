#pragma once
// Geometry of painted strokes and crosswalk stripes, in any consistent length unit (metres for
// both the BEV and the ego-view; the BEV converts to pixels only when drawing).
#include <Eigen/Core>

#include <array>
#include <optional>
#include <vector>

#include "geometry/polyline.h"

namespace tbv {

/// An arc-length interval [start, end] along a polyline.
struct ArcInterval {
  double start = 0.0;
  double end = 0.0;
};

/// The dashes of a line of length `length`: the pattern on/off/on/... starts with a dash at
/// arc length 0 and is stretched to fill the whole length with a whole number m of pieces,
/// m = floor(2 L / (on + off)) (TbV: floor(L / 1 m) for 1 m on / 1 m off). Shorter than one
/// piece: no dash at all (as the reference). Non-positive on/off or length: empty.
std::vector<ArcInterval> dash_intervals(double length, double on, double off);

/// The part of the polyline between arc lengths s0 <= s1 (clamped), following its vertices.
Polyline2 sub_polyline(const Polyline2& polyline, const std::vector<double>& cumulative, double s0,
                       double s1);

/// The dash pieces of a polyline (phase restarting at its first vertex). `end_trim` shortens
/// every dash at both ends (a stroke with round caps of radius w/2 passes end_trim = w/2 so the
/// painted dash, caps included, is exactly `on` long); a dash shorter than 2 end_trim shrinks
/// to its midpoint (a two-point piece of zero length, drawn as a dot).
std::vector<Polyline2> dash_pieces(const Polyline2& polyline, double on, double off, double end_trim = 0.0);

/// The rectangle fitted to a crosswalk's two edges (docs/method.md §5.7): edge A (the shorter one,
/// v0 -> v1 in stored order) and v2 where the normal through v0 meets edge B's line,
/// v3 = v2 + (v1 - v0). length() = |v1 - v0| is measured along the walking axis.
struct CrosswalkRectangle {
  Eigen::Vector2d v0 = Eigen::Vector2d::Zero();
  Eigen::Vector2d v1 = Eigen::Vector2d::Zero();
  Eigen::Vector2d v2 = Eigen::Vector2d::Zero();
  Eigen::Vector2d v3 = Eigen::Vector2d::Zero();
  double length() const { return (v1 - v0).norm(); }
};

/// The fit; std::nullopt when A has zero length or neither normal (+90 deg, then -90 deg, 10 km
/// long) meets B extended 10 km at both ends (the reference raises here).
std::optional<CrosswalkRectangle> fit_crosswalk_rectangle(const std::array<Eigen::Vector2d, 2>& edge1,
                                                          const std::array<Eigen::Vector2d, 2>& edge2);

/// One stripe quad (corners in order) and its colour.
struct CrosswalkStripe {
  std::array<Eigen::Vector2d, 4> corners;
  bool white = false;  // even stripes (from the v0 end) gray, odd ones white
};

/// n = ceil(L / stripe_length) points on v0 -> v1 and on v2 -> v3, quads (i, i + 1) for
/// i = 0 .. n - 2 (n - 1 stripes, stripe 0 gray). TbV: stripe_length 0.5 m, n = ceil(2 L).
std::vector<CrosswalkStripe> crosswalk_stripes(const CrosswalkRectangle& rectangle, double stripe_length);

}  // namespace tbv
