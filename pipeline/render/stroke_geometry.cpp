#include "render/stroke_geometry.h"

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"

namespace tbv {
namespace {

// Tolerance on "a whole number of pieces fits": floor(3.0000000000000004) and floor(2.9999999999)
// must both count 3, so that a length computed with rounding noise keeps its dash count.
constexpr double kCountTolerance = 1e-9;

// The reference's "infinite" ray and edge extension (10 km), far beyond any crosswalk.
constexpr double kFarDistance = 10'000.0;

}  // namespace

std::vector<ArcInterval> dash_intervals(double length, double on, double off) {
  std::vector<ArcInterval> dashes;
  if (!(length > 0.0) || !(on > 0.0) || !(off > 0.0) || !std::isfinite(length)) return dashes;
  const double pieces = std::floor(2.0 * length / (on + off) + kCountTolerance);
  if (pieces < 1.0) return dashes;
  const auto count = static_cast<long long>(pieces);
  const long long n_on = (count + 1) / 2;
  const long long n_off = count / 2;
  const double stretch = length / (static_cast<double>(n_on) * on + static_cast<double>(n_off) * off);
  const double on_len = on * stretch;
  const double period = (on + off) * stretch;
  for (long long i = 0; i < n_on; ++i) {
    const double start = static_cast<double>(i) * period;
    dashes.push_back({start, std::min(start + on_len, length)});
  }
  return dashes;
}

Polyline2 sub_polyline(const Polyline2& polyline, const std::vector<double>& cumulative, double s0,
                       double s1) {
  Polyline2 piece;
  if (polyline.empty() || cumulative.size() != polyline.size()) return piece;
  const double total = cumulative.back();
  s0 = std::clamp(s0, 0.0, total);
  s1 = std::clamp(s1, s0, total);
  piece.push_back(point_at_arc_length(polyline, s0));
  // Interior vertices strictly between s0 and s1 keep the piece on the curve.
  const auto first = std::upper_bound(cumulative.begin(), cumulative.end(), s0);
  for (auto it = first; it != cumulative.end() && *it < s1; ++it)
    piece.push_back(polyline[static_cast<std::size_t>(it - cumulative.begin())]);
  piece.push_back(point_at_arc_length(polyline, s1));
  return piece;
}

std::vector<Polyline2> dash_pieces(const Polyline2& polyline, double on, double off, double end_trim) {
  std::vector<Polyline2> pieces;
  if (polyline.size() < 2) return pieces;
  const std::vector<double> cumulative = cumulative_lengths(polyline);
  const double trim = std::max(0.0, end_trim);
  for (const ArcInterval& dash : dash_intervals(cumulative.back(), on, off)) {
    double start = dash.start + trim;
    double end = dash.end - trim;
    if (start > end) start = end = 0.5 * (dash.start + dash.end);
    pieces.push_back(sub_polyline(polyline, cumulative, start, end));
  }
  return pieces;
}

std::optional<CrosswalkRectangle> fit_crosswalk_rectangle(const std::array<Eigen::Vector2d, 2>& edge1,
                                                          const std::array<Eigen::Vector2d, 2>& edge2) {
  const bool first_is_shorter = (edge1[1] - edge1[0]).norm() <= (edge2[1] - edge2[0]).norm();
  const auto& a = first_is_shorter ? edge1 : edge2;
  const auto& b = first_is_shorter ? edge2 : edge1;
  const Eigen::Vector2d a_dir = a[1] - a[0];
  const Eigen::Vector2d b_dir = b[1] - b[0];
  if (!(a_dir.norm() > 0.0) || !(b_dir.norm() > 0.0) || !a_dir.allFinite() || !b_dir.allFinite())
    return std::nullopt;
  const Eigen::Vector2d normal = left_perpendicular(a_dir.normalized());
  const Eigen::Vector2d b_unit = b_dir.normalized();
  const Eigen::Vector2d b_start = b[0] - kFarDistance * b_unit;
  const Eigen::Vector2d b_end = b[1] + kFarDistance * b_unit;
  for (const double sign : {+1.0, -1.0}) {
    const Eigen::Vector2d ray_end = a[0] + sign * kFarDistance * normal;
    if (const auto hit = segment_intersection(a[0], ray_end, b_start, b_end)) {
      CrosswalkRectangle rectangle;
      rectangle.v0 = a[0];
      rectangle.v1 = a[1];
      rectangle.v2 = hit->point;
      rectangle.v3 = hit->point + a_dir;
      return rectangle;
    }
  }
  return std::nullopt;
}

std::vector<CrosswalkStripe> crosswalk_stripes(const CrosswalkRectangle& rectangle, double stripe_length) {
  std::vector<CrosswalkStripe> stripes;
  const double length = rectangle.length();
  if (!(stripe_length > 0.0) || !std::isfinite(length)) return stripes;
  const double points = std::ceil(length / stripe_length - kCountTolerance);
  if (points < 2.0) return stripes;
  const int n = static_cast<int>(std::min(points, 1e6));
  const Polyline2 near_side = resample_by_arc_length(Polyline2{rectangle.v0, rectangle.v1}, n);
  const Polyline2 far_side = resample_by_arc_length(Polyline2{rectangle.v2, rectangle.v3}, n);
  for (int i = 0; i + 1 < n; ++i) {
    const auto k = static_cast<std::size_t>(i);
    stripes.push_back({{near_side[k], near_side[k + 1], far_side[k + 1], far_side[k]}, i % 2 == 1});
  }
  return stripes;
}

}  // namespace tbv
