#include "sim/world_texture.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/error.h"
#include "geometry/polygon.h"

namespace tbv::sim {

namespace {

using Vec2 = Eigen::Vector2d;

// ---------------------------------------------------------------- small helpers
double clamp01(double v) {
  return std::clamp(v, 0.0, 1.0);
}

/// Box-filter coverage of a half-plane edge at signed distance e (positive = inside).
double edge_coverage(double e, double footprint) {
  if (footprint <= 1e-9) return e >= 0 ? 1.0 : 0.0;
  return clamp01(e / footprint + 0.5);
}

double cross2(const Vec2& a, const Vec2& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool segments_cross(const Vec2& p, const Vec2& q, const Vec2& a, const Vec2& b) {
  const double d1 = cross2(q - p, a - p), d2 = cross2(q - p, b - p);
  // Half-open rule on the edge endpoints so a vertex is counted once.
  if ((d1 > 0) == (d2 > 0)) return false;
  const double d3 = cross2(b - a, p - a), d4 = cross2(b - a, q - a);
  return (d3 > 0) != (d4 > 0);
}

double segment_distance(const Vec2& q, const Vec2& a, const Vec2& b, double* t_out = nullptr) {
  const Vec2 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  if (t_out) *t_out = t;
  return (a + ab * t - q).norm();
}

double lattice(std::int64_t ix, std::int64_t iy, std::uint64_t seed) {
  const std::uint64_t h = mix64(
      seed ^ mix64(static_cast<std::uint64_t>(ix) * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(iy)));
  return static_cast<double>(h >> 11) / static_cast<double>(1ull << 53) * 2.0 - 1.0;
}

/// Smooth value noise in [-1, 1] on a lattice of `cell` metres.
double value_noise(double x, double y, double cell, std::uint64_t seed) {
  const double fx = x / cell, fy = y / cell;
  const double ix = std::floor(fx), iy = std::floor(fy);
  auto fade = [](double t) { return t * t * (3 - 2 * t); };
  const double tx = fade(fx - ix), ty = fade(fy - iy);
  const auto i = static_cast<std::int64_t>(ix), j = static_cast<std::int64_t>(iy);
  const double a = lattice(i, j, seed), b = lattice(i + 1, j, seed);
  const double c = lattice(i, j + 1, seed), d = lattice(i + 1, j + 1, seed);
  return (a + (b - a) * tx) * (1 - ty) + (c + (d - c) * tx) * ty;
}

/// Octave weight: fades a noise octave out once the footprint exceeds its cell.
double octave_weight(double cell, double footprint) {
  return clamp01(1.0 - footprint / cell);
}

Rgb lerp(const Rgb& a, const Rgb& b, double t) {
  return a + (b - a) * static_cast<float>(t);
}

nlohmann::json rgb_json(const Rgb& c) {
  return {c.x(), c.y(), c.z()};
}
Rgb rgb_from(const nlohmann::json& j) {
  return {j.at(0).get<float>(), j.at(1).get<float>(), j.at(2).get<float>()};
}
nlohmann::json line_json(const Polyline2& l) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& p : l) a.push_back({p.x(), p.y()});
  return a;
}
Polyline2 line_from(const nlohmann::json& j) {
  Polyline2 l;
  for (const auto& p : j) l.emplace_back(p.at(0).get<double>(), p.at(1).get<double>());
  return l;
}

// ---------------------------------------------------------------- lane marks -> strokes
struct LineSpec {
  double offset;
  bool dashed;
  bool is_double;
};

std::vector<LineSpec> mark_lines(LaneMarkType m, bool right_side, double o) {
  using L = LaneMarkType;
  switch (m) {
    case L::SolidWhite:
    case L::SolidYellow:
    case L::SolidBlue: return {{0, false, false}};
    case L::DashedWhite:
    case L::DashedYellow: return {{0, true, false}};
    case L::DoubleSolidWhite:
    case L::DoubleSolidYellow: return {{o, false, true}, {-o, false, true}};
    case L::DoubleDashWhite:
    case L::DoubleDashYellow: return {{o, true, true}, {-o, true, true}};
    // The first-named pattern is on the lane's side (AV2 describes a double mark from inside out).
    case L::SolidDashWhite:
    case L::SolidDashYellow:
      return right_side ? std::vector<LineSpec>{{o, false, true}, {-o, true, true}}
                        : std::vector<LineSpec>{{o, true, true}, {-o, false, true}};
    case L::DashSolidWhite:
    case L::DashSolidYellow:
      return right_side ? std::vector<LineSpec>{{o, true, true}, {-o, false, true}}
                        : std::vector<LineSpec>{{o, false, true}, {-o, true, true}};
    case L::None:
    case L::Unknown: return {};
  }
  return {};
}

Rgb mark_rgb(LaneMarkType m, const TextureParams& p) {
  using L = LaneMarkType;
  switch (m) {
    case L::DashedYellow:
    case L::DoubleSolidYellow:
    case L::DoubleDashYellow:
    case L::SolidYellow:
    case L::SolidDashYellow:
    case L::DashSolidYellow: return p.yellow_paint;
    case L::SolidBlue: return p.blue_paint;
    default: return p.white_paint;
  }
}

std::pair<std::int64_t, std::int64_t> cm_key(const Eigen::Vector3d& v) {
  return {std::llround(v.x() * 50.0), std::llround(v.y() * 50.0)};  // 2 cm buckets
}

PaintPolygon band(const Vec2& a, const Vec2& b, double width, const Rgb& color, std::string source) {
  const Vec2 n = left_perpendicular((b - a).normalized()) * (width / 2);
  return {{a - n, b - n, b + n, a + n}, color, std::move(source)};
}

}  // namespace

// ---------------------------------------------------------------- params JSON
void to_json(nlohmann::json& j, const TextureParams& p) {
  j = {{"seed", std::to_string(p.seed)},
       {"asphalt", rgb_json(p.asphalt)},
       {"kerb", rgb_json(p.kerb)},
       {"sidewalk", rgb_json(p.sidewalk)},
       {"grass", rgb_json(p.grass)},
       {"white_paint", rgb_json(p.white_paint)},
       {"yellow_paint", rgb_json(p.yellow_paint)},
       {"blue_paint", rgb_json(p.blue_paint)},
       {"kerb_width_m", p.kerb_width_m},
       {"sidewalk_width_m", p.sidewalk_width_m},
       {"line_width_m", p.line_width_m},
       {"double_line_width_m", p.double_line_width_m},
       {"double_line_offset_m", p.double_line_offset_m},
       {"dash_on_m", p.dash_on_m},
       {"dash_off_m", p.dash_off_m},
       {"stop_line_width_m", p.stop_line_width_m},
       {"crosswalk_bar_m", p.crosswalk_bar_m},
       {"crosswalk_period_m", p.crosswalk_period_m},
       {"crosswalk_inset_m", p.crosswalk_inset_m},
       {"noise_amplitude", p.noise_amplitude}};
}

void from_json(const nlohmann::json& j, TextureParams& p) {
  p.seed = std::stoull(j.at("seed").get<std::string>());
  p.asphalt = rgb_from(j.at("asphalt"));
  p.kerb = rgb_from(j.at("kerb"));
  p.sidewalk = rgb_from(j.at("sidewalk"));
  p.grass = rgb_from(j.at("grass"));
  p.white_paint = rgb_from(j.at("white_paint"));
  p.yellow_paint = rgb_from(j.at("yellow_paint"));
  p.blue_paint = rgb_from(j.at("blue_paint"));
  p.kerb_width_m = j.at("kerb_width_m").get<double>();
  p.sidewalk_width_m = j.at("sidewalk_width_m").get<double>();
  p.line_width_m = j.at("line_width_m").get<double>();
  p.double_line_width_m = j.at("double_line_width_m").get<double>();
  p.double_line_offset_m = j.at("double_line_offset_m").get<double>();
  p.dash_on_m = j.at("dash_on_m").get<double>();
  p.dash_off_m = j.at("dash_off_m").get<double>();
  p.stop_line_width_m = j.at("stop_line_width_m").get<double>();
  p.crosswalk_bar_m = j.at("crosswalk_bar_m").get<double>();
  p.crosswalk_period_m = j.at("crosswalk_period_m").get<double>();
  p.crosswalk_inset_m = j.at("crosswalk_inset_m").get<double>();
  p.noise_amplitude = j.at("noise_amplitude").get<double>();
}

// ---------------------------------------------------------------- paint from a map
std::vector<PaintPolygon> crosswalk_bars(const Vec2& e1a, const Vec2& e1b, const Vec2& e2a, const Vec2& e2b,
                                         const TextureParams& p, const std::string& source) {
  const double len = std::min((e1b - e1a).norm(), (e2b - e2a).norm());
  const Vec2 u1 = (e1b - e1a).normalized(), u2 = (e2b - e2a).normalized();
  const double width = (e2a - e1a).norm();
  std::vector<PaintPolygon> bars;
  if (len < p.crosswalk_bar_m || width <= 2 * p.crosswalk_inset_m) return bars;
  const int n = static_cast<int>(std::floor((len - p.crosswalk_bar_m) / p.crosswalk_period_m)) + 1;
  const double margin = (len - ((n - 1) * p.crosswalk_period_m + p.crosswalk_bar_m)) / 2;
  const double f0 = p.crosswalk_inset_m / width;
  for (int k = 0; k < n; ++k) {
    const double t0 = margin + k * p.crosswalk_period_m, t1 = t0 + p.crosswalk_bar_m;
    auto at = [&](double t, double f) { return Vec2((e1a + u1 * t) * (1 - f) + (e2a + u2 * t) * f); };
    bars.push_back({{at(t0, f0), at(t1, f0), at(t1, 1 - f0), at(t0, 1 - f0)}, p.white_paint, source});
  }
  return bars;
}

PaintSet paint_from_map(const VectorMap& map, const TextureParams& p) {
  PaintSet paint;
  std::set<std::array<std::int64_t, 4>> seen;
  auto boundary_key = [](const Polyline3& b) {
    auto a = cm_key(b.front()), z = cm_key(b.back());
    if (z < a) std::swap(a, z);
    return std::array<std::int64_t, 4>{a.first, a.second, z.first, z.second};
  };
  for (const auto& lane : map.lane_segments) {
    for (int side = 0; side < 2; ++side) {
      const bool right = side == 1;
      const Polyline3& boundary = right ? lane.right_boundary : lane.left_boundary;
      const LaneMarkType mark = right ? lane.right_mark : lane.left_mark;
      const auto lines = mark_lines(mark, right, p.double_line_offset_m);
      if (lines.empty() || boundary.size() < 2 || !seen.insert(boundary_key(boundary)).second) continue;
      const Polyline2 xy = to_xy(boundary);
      for (std::size_t i = 0; i < lines.size(); ++i) {
        PaintStroke s;
        s.line = lines[i].offset == 0 ? xy : offset_polyline(xy, lines[i].offset);
        s.half_width_m = (lines[i].is_double ? p.double_line_width_m : p.line_width_m) / 2;
        s.color = mark_rgb(mark, p);
        s.dashed = lines[i].dashed;
        s.source = fmt::format("lane:{}:{}{}", lane.id, right ? "right" : "left",
                               lines.size() > 1 ? (i == 0 ? ":a" : ":b") : "");
        paint.strokes.push_back(std::move(s));
      }
    }
  }
  // Stop lines where a lane enters an intersection from a road (not between intersection lanes).
  std::set<std::array<std::int64_t, 4>> stop_seen;
  for (const auto& lane : map.lane_segments) {
    if (!lane.is_intersection || lane.left_boundary.empty() || lane.right_boundary.empty()) continue;
    bool from_road = lane.predecessors.empty();
    for (auto id : lane.predecessors) {
      const LaneSegment* pred = map.find_lane(id);
      if (!pred || !pred->is_intersection) from_road = true;
    }
    if (!from_road) continue;
    const Polyline3 key_line{lane.right_boundary.front(), lane.left_boundary.front()};
    if (!stop_seen.insert(boundary_key(key_line)).second) continue;
    paint.polygons.push_back(band(lane.right_boundary.front().head<2>(), lane.left_boundary.front().head<2>(),
                                  p.stop_line_width_m, p.white_paint, fmt::format("stop_line:{}", lane.id)));
  }
  for (const auto& pc : map.pedestrian_crossings) {
    auto bars = crosswalk_bars(pc.edge1[0].head<2>(), pc.edge1[1].head<2>(), pc.edge2[0].head<2>(),
                               pc.edge2[1].head<2>(), p, fmt::format("crosswalk:{}", pc.id));
    paint.polygons.insert(paint.polygons.end(), bars.begin(), bars.end());
  }
  return paint;
}

// ---------------------------------------------------------------- WorldTexture
WorldTexture::WorldTexture(TextureParams params, std::vector<Polyline2> drivable_areas, PaintSet paint)
    : p_(std::move(params)), drivable_(std::move(drivable_areas)), paint_(std::move(paint)) {
  for (auto& ring : drivable_)
    if (ring.size() > 1 && ring.front() == ring.back()) ring.pop_back();  // keep rings open
  build_zone_index();
  build_paint_index();
}

void WorldTexture::build_zone_index() {
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (const auto& ring : drivable_)
    for (const auto& q : ring) {
      xmin = std::min(xmin, q.x());
      ymin = std::min(ymin, q.y());
      xmax = std::max(xmax, q.x());
      ymax = std::max(ymax, q.y());
    }
  if (drivable_.empty()) return;
  const double pad = kZoneRadius + 2 * zcell_;
  // Odd offsets keep cell centres off the round coordinates maps are made of (a centre exactly
  // on an edge would make its inside flag ambiguous).
  zx0_ = std::floor(xmin - pad) - 0.1234567;
  zy0_ = std::floor(ymin - pad) - 0.3765431;
  zcols_ = static_cast<int>(std::ceil((xmax + pad - zx0_) / zcell_));
  zrows_ = static_cast<int>(std::ceil((ymax + pad - zy0_) / zcell_));
  zone_.assign(static_cast<std::size_t>(zcols_) * zrows_, ZoneCell{});
  const double half_diag = zcell_ * std::sqrt(0.5) * 1.001;

  std::vector<Eigen::Vector4d> boxes;
  for (const auto& ring : drivable_) {
    Eigen::Vector4d b(1e300, 1e300, -1e300, -1e300);
    for (const auto& q : ring)
      b = Eigen::Vector4d(std::min(b[0], q.x()), std::min(b[1], q.y()), std::max(b[2], q.x()),
                          std::max(b[3], q.y()));
    boxes.push_back(b);
  }
  auto inside_any = [&](const Vec2& q, int skip) {
    for (std::size_t i = 0; i < drivable_.size(); ++i) {
      if (static_cast<int>(i) == skip) continue;
      const auto& b = boxes[i];
      if (q.x() < b[0] || q.x() > b[2] || q.y() < b[1] || q.y() > b[3]) continue;
      if (point_in_polygon(q, drivable_[i])) return true;
    }
    return false;
  };
  auto centre = [&](int r, int c) { return Vec2(zx0_ + (c + 0.5) * zcell_, zy0_ + (r + 0.5) * zcell_); };
  auto for_cells_near = [&](const Vec2& a, const Vec2& b, double reach, auto&& fn) {
    const int c0 =
        std::max(0, static_cast<int>(std::floor((std::min(a.x(), b.x()) - reach - zx0_) / zcell_)));
    const int c1 =
        std::min(zcols_ - 1, static_cast<int>(std::floor((std::max(a.x(), b.x()) + reach - zx0_) / zcell_)));
    const int r0 =
        std::max(0, static_cast<int>(std::floor((std::min(a.y(), b.y()) - reach - zy0_) / zcell_)));
    const int r1 =
        std::min(zrows_ - 1, static_cast<int>(std::floor((std::max(a.y(), b.y()) + reach - zy0_) / zcell_)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c)
        if (segment_distance(centre(r, c), a, b) <= reach)
          fn(zone_[static_cast<std::size_t>(r) * zcols_ + c], r, c);
  };

  for (std::uint32_t pi = 0; pi < drivable_.size(); ++pi) {
    const auto& ring = drivable_[pi];
    const bool ccw = signed_area(ring) > 0;
    for (std::uint32_t vi = 0; vi < ring.size(); ++vi) {
      const Vec2 a = ring[vi], b = ring[(vi + 1) % ring.size()];
      for_cells_near(a, b, half_diag, [&](ZoneCell& cell, int r, int c) {
        auto it = std::find(cell.polygons.begin(), cell.polygons.end(), pi);
        if (it == cell.polygons.end()) {
          cell.polygons.push_back(pi);
          cell.centre_inside.push_back(point_in_polygon(centre(r, c), ring) ? 1 : 0);
        }
        cell.parity_edges.push_back({pi, vi});
      });
      // Outer-boundary pieces: sub-segments whose outside neighbourhood is not drivable.
      const double len = (b - a).norm();
      const int pieces = std::max(1, static_cast<int>(std::ceil(len / 0.5)));
      const Vec2 out_n =
          ccw ? Vec2((b - a).y(), -(b - a).x()).normalized() : Vec2(-(b - a).y(), (b - a).x()).normalized();
      for (int k = 0; k < pieces; ++k) {
        const Vec2 p0 = a + (b - a) * (static_cast<double>(k) / pieces);
        const Vec2 p1 = a + (b - a) * (static_cast<double>(k + 1) / pieces);
        if (inside_any((p0 + p1) / 2 + out_n * 0.02, -1)) continue;
        for_cells_near(p0, p1, kZoneRadius + half_diag, [&](ZoneCell& cell, int, int) {
          cell.exterior.push_back({p0, p1});
        });
      }
    }
  }
  for (int r = 0; r < zrows_; ++r)
    for (int c = 0; c < zcols_; ++c) {
      ZoneCell& cell = zone_[static_cast<std::size_t>(r) * zcols_ + c];
      // Sort the boundary pieces by distance from the centre so queries can stop early.
      std::vector<std::pair<double, std::size_t>> order;
      for (std::size_t k = 0; k < cell.exterior.size(); ++k)
        order.emplace_back(segment_distance(centre(r, c), cell.exterior[k][0], cell.exterior[k][1]), k);
      std::sort(order.begin(), order.end());
      std::vector<std::array<Vec2, 2>> sorted;
      for (const auto& [d, k] : order) {
        sorted.push_back(cell.exterior[k]);
        cell.exterior_lb.push_back(d);
      }
      cell.exterior = std::move(sorted);
      // Inside status of the polygons with no edge near the cell is that of the centre.
      const Vec2 q = centre(r, c);
      for (std::size_t i = 0; i < drivable_.size() && !cell.centre_inside_union; ++i) {
        if (std::find(cell.polygons.begin(), cell.polygons.end(), i) != cell.polygons.end()) continue;
        const auto& b = boxes[i];
        if (q.x() < b[0] || q.x() > b[2] || q.y() < b[1] || q.y() > b[3]) continue;
        cell.centre_inside_union = point_in_polygon(q, drivable_[i]);
      }
    }
}

double WorldTexture::drivable_signed_distance(double x, double y, double limit) const {
  limit = std::min(limit, kZoneRadius);
  if (zone_.empty()) return limit;
  const int c = static_cast<int>(std::floor((x - zx0_) / zcell_));
  const int r = static_cast<int>(std::floor((y - zy0_) / zcell_));
  if (c < 0 || r < 0 || c >= zcols_ || r >= zrows_) return limit;
  const ZoneCell& cell = zone_[static_cast<std::size_t>(r) * zcols_ + c];
  const Vec2 q(x, y), centre(zx0_ + (c + 0.5) * zcell_, zy0_ + (r + 0.5) * zcell_);
  bool inside = cell.centre_inside_union;
  for (std::size_t i = 0; i < cell.polygons.size() && !inside; ++i) {
    bool in = cell.centre_inside[i] != 0;
    const auto& ring = drivable_[cell.polygons[i]];
    for (const auto& e : cell.parity_edges)
      if (e.polygon == cell.polygons[i] &&
          segments_cross(centre, q, ring[e.vertex], ring[(e.vertex + 1) % ring.size()]))
        in = !in;
    inside = in;
  }
  // |q - centre| <= half diagonal, so a piece whose centre distance exceeds best + that bound
  // cannot be closer (triangle inequality); pieces are sorted by centre distance.
  const double slack = (q - centre).norm();
  double d = limit;
  for (std::size_t k = 0; k < cell.exterior.size(); ++k) {
    if (cell.exterior_lb[k] - slack > d) break;
    d = std::min(d, segment_distance(q, cell.exterior[k][0], cell.exterior[k][1]));
  }
  return inside ? -d : d;
}

void WorldTexture::build_paint_index() {
  stroke_arclength_.clear();
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  auto grow = [&](const Polyline2& l) {
    for (const auto& q : l) {
      xmin = std::min(xmin, q.x());
      ymin = std::min(ymin, q.y());
      xmax = std::max(xmax, q.x());
      ymax = std::max(ymax, q.y());
    }
  };
  for (const auto& s : paint_.strokes) {
    grow(s.line);
    stroke_arclength_.push_back(cumulative_lengths(s.line));
  }
  for (const auto& p : paint_.polygons) grow(p.ring);
  if (xmin > xmax) return;
  px0_ = std::floor(xmin - 2 * pcell_);
  py0_ = std::floor(ymin - 2 * pcell_);
  pcols_ = static_cast<int>(std::ceil((xmax + 2 * pcell_ - px0_) / pcell_));
  prows_ = static_cast<int>(std::ceil((ymax + 2 * pcell_ - py0_) / pcell_));
  paint_cells_.assign(static_cast<std::size_t>(pcols_) * prows_, {});
  auto add_box = [&](double x0, double y0, double x1, double y1, PaintRef ref) {
    const int c0 = std::max(0, static_cast<int>(std::floor((x0 - px0_) / pcell_)));
    const int c1 = std::min(pcols_ - 1, static_cast<int>(std::floor((x1 - px0_) / pcell_)));
    const int r0 = std::max(0, static_cast<int>(std::floor((y0 - py0_) / pcell_)));
    const int r1 = std::min(prows_ - 1, static_cast<int>(std::floor((y1 - py0_) / pcell_)));
    for (int r = r0; r <= r1; ++r)
      for (int c = c0; c <= c1; ++c) paint_cells_[static_cast<std::size_t>(r) * pcols_ + c].push_back(ref);
  };
  constexpr double kMaxFootprintHalf = 0.3;
  for (std::uint32_t i = 0; i < paint_.strokes.size(); ++i) {
    const auto& s = paint_.strokes[i];
    const double m = s.half_width_m + kMaxFootprintHalf;
    for (std::uint32_t k = 0; k + 1 < s.line.size(); ++k) {
      const Vec2 &a = s.line[k], &b = s.line[k + 1];
      add_box(std::min(a.x(), b.x()) - m, std::min(a.y(), b.y()) - m, std::max(a.x(), b.x()) + m,
              std::max(a.y(), b.y()) + m, {i, k, false});
    }
  }
  for (std::uint32_t i = 0; i < paint_.polygons.size(); ++i) {
    double x0 = 1e300, y0 = 1e300, x1 = -1e300, y1 = -1e300;
    for (const auto& q : paint_.polygons[i].ring) {
      x0 = std::min(x0, q.x());
      y0 = std::min(y0, q.y());
      x1 = std::max(x1, q.x());
      y1 = std::max(y1, q.y());
    }
    add_box(x0 - kMaxFootprintHalf, y0 - kMaxFootprintHalf, x1 + kMaxFootprintHalf, y1 + kMaxFootprintHalf,
            {i, 0, true});
  }
}

double WorldTexture::composite_paint(double x, double y, double fp, Rgb* color) const {
  if (paint_cells_.empty()) return 0.0;
  const int c = static_cast<int>(std::floor((x - px0_) / pcell_));
  const int r = static_cast<int>(std::floor((y - py0_) / pcell_));
  if (c < 0 || r < 0 || c >= pcols_ || r >= prows_) return 0.0;
  const auto& refs = paint_cells_[static_cast<std::size_t>(r) * pcols_ + c];
  const Vec2 q(x, y);
  const double period = p_.dash_on_m + p_.dash_off_m;
  double total = 0.0;
  std::size_t i = 0;
  while (i < refs.size()) {
    const PaintRef first = refs[i];
    double cover = 0.0;
    const Rgb* paint_color = nullptr;
    if (first.polygon) {
      const PaintPolygon& poly = paint_.polygons[first.primitive];
      const auto& ring = poly.ring;
      const bool ccw = signed_area(ring) > 0;
      double sd = -1e300;  // max over edges of the outside distance (convex ring)
      for (std::size_t k = 0; k < ring.size(); ++k) {
        const Vec2 a = ring[k], b = ring[(k + 1) % ring.size()];
        const Vec2 n =
            ccw ? Vec2((b - a).y(), -(b - a).x()).normalized() : Vec2(-(b - a).y(), (b - a).x()).normalized();
        sd = std::max(sd, (q - a).dot(n));
      }
      cover = edge_coverage(-sd, fp);
      paint_color = &poly.color;
      ++i;
    } else {
      const PaintStroke& s = paint_.strokes[first.primitive];
      const auto& arc = stroke_arclength_[first.primitive];
      for (; i < refs.size() && !refs[i].polygon && refs[i].primitive == first.primitive; ++i) {
        const std::uint32_t k = refs[i].segment;
        double t = 0;
        const double d = segment_distance(q, s.line[k], s.line[k + 1], &t);
        double cv = edge_coverage(s.half_width_m - d, fp);
        if (cv > 0 && s.dashed) {
          const double along = arc[k] + t * (arc[k + 1] - arc[k]);
          const double m = std::fmod(along, period);
          const double e =
              m < p_.dash_on_m ? std::min(m, p_.dash_on_m - m) : -std::min(m - p_.dash_on_m, period - m);
          cv *= edge_coverage(e, fp);
        }
        cover = std::max(cover, cv);
      }
      paint_color = &s.color;
    }
    if (cover > 0) {
      *color = lerp(*color, *paint_color, cover);
      total = std::max(total, cover);
    }
  }
  return total;
}

Rgb WorldTexture::ground_color(double x, double y, double fp) const {
  const double sd = drivable_signed_distance(x, y, p_.sidewalk_width_m + fp + 0.1);
  const std::uint64_t seed = p_.seed;
  const double a = p_.noise_amplitude;
  Rgb color = p_.asphalt;
  if (sd < fp) {  // asphalt contributes
    const double n = a * (value_noise(x, y, 0.6, seed) * octave_weight(0.6, fp) +
                          0.5 * value_noise(x, y, 0.15, seed + 1) * octave_weight(0.15, fp) +
                          0.4 * value_noise(x, y, 5.0, seed + 2));
    color = p_.asphalt + Rgb::Constant(static_cast<float>(n));
  }
  if (sd > -fp) {
    const double w_kerb = edge_coverage(sd, fp);
    const double w_walk = edge_coverage(sd - p_.kerb_width_m, fp);
    const double w_grass = edge_coverage(sd - p_.sidewalk_width_m, fp);
    const Rgb walk = p_.sidewalk + Rgb::Constant(static_cast<float>(
                                       0.6 * a * value_noise(x, y, 0.3, seed + 3) * octave_weight(0.3, fp)));
    const double g =
        value_noise(x, y, 0.4, seed + 4) * octave_weight(0.4, fp) + 0.6 * value_noise(x, y, 3.0, seed + 5);
    const Rgb grass =
        p_.grass + Rgb(static_cast<float>(10 * g), static_cast<float>(14 * g), static_cast<float>(6 * g));
    color = lerp(color, p_.kerb, w_kerb);
    color = lerp(color, walk, w_walk);
    color = lerp(color, grass, w_grass);
  }
  return color;
}

Rgb WorldTexture::color_at(double x, double y, double footprint_m) const {
  const double fp = std::clamp(footprint_m, 0.0, 0.6);
  Rgb color = ground_color(x, y, fp);
  composite_paint(x, y, fp, &color);
  return color;
}

double WorldTexture::paint_coverage(double x, double y, double footprint_m) const {
  Rgb dummy = Rgb::Zero();
  return composite_paint(x, y, std::clamp(footprint_m, 0.0, 0.6), &dummy);
}

nlohmann::json WorldTexture::to_json() const {
  nlohmann::json j;
  j["params"] = p_;
  j["drivable_areas"] = nlohmann::json::array();
  for (const auto& ring : drivable_) j["drivable_areas"].push_back(line_json(ring));
  j["strokes"] = nlohmann::json::array();
  for (const auto& s : paint_.strokes)
    j["strokes"].push_back({{"line", line_json(s.line)},
                            {"half_width_m", s.half_width_m},
                            {"color", rgb_json(s.color)},
                            {"dashed", s.dashed},
                            {"source", s.source}});
  j["polygons"] = nlohmann::json::array();
  for (const auto& p : paint_.polygons)
    j["polygons"].push_back(
        {{"ring", line_json(p.ring)}, {"color", rgb_json(p.color)}, {"source", p.source}});
  return j;
}

WorldTexture WorldTexture::from_json(const nlohmann::json& j) {
  try {
    TextureParams params = j.at("params").get<TextureParams>();
    std::vector<Polyline2> rings;
    for (const auto& r : j.at("drivable_areas")) rings.push_back(line_from(r));
    PaintSet paint;
    for (const auto& s : j.at("strokes"))
      paint.strokes.push_back({line_from(s.at("line")), s.at("half_width_m").get<double>(),
                               rgb_from(s.at("color")), s.at("dashed").get<bool>(),
                               s.at("source").get<std::string>()});
    for (const auto& p : j.at("polygons"))
      paint.polygons.push_back(
          {line_from(p.at("ring")), rgb_from(p.at("color")), p.at("source").get<std::string>()});
    return WorldTexture(std::move(params), std::move(rings), std::move(paint));
  } catch (const nlohmann::json::exception& e) {
    fail("truth.json: world_texture", "malformed: {}", e.what());
  }
}

}  // namespace tbv::sim
