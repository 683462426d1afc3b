#include "render/map_rasterizer.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "geometry/polyline.h"
#include "render/bev_draw.h"
#include "render/stroke_geometry.h"

namespace tbv {
namespace {

double width_px(double width_m, const BevCanvas& canvas) {
  return width_m / canvas.resolution();
}

EdgeMode edge_mode(const MapRasterOptions& options) {
  return options.anti_alias ? EdgeMode::AntiAliased : EdgeMode::Hard;
}

LaneRenderFlags flags_of(const RenderFlags& flags, std::int64_t lane_id) {
  const auto it = flags.find(lane_id);
  return it == flags.end() ? LaneRenderFlags{} : it->second;
}

void count(RasterStats* stats, int RasterStats::*field, int n = 1) {
  if (stats != nullptr) stats->*field += n;
}

}  // namespace

MapRasterizer::MapRasterizer(MapRasterOptions options) : options_(options) {}

cv::Mat MapRasterizer::render(const VectorMap& map, const BevCanvas& canvas, const RenderFlags& flags,
                              RasterStats* stats) const {
  cv::Mat image(canvas.cv_size(), CV_8UC3, cv::Scalar::all(0));
  BevPainter painter(image, canvas, edge_mode(options_));
  draw_layers(painter, map, flags, stats);
  return image;
}

void MapRasterizer::draw_layers(BevPainter& painter, const VectorMap& map, const RenderFlags& flags,
                                RasterStats* stats) const {
  draw_drivable_areas(painter, map, stats);
  draw_lane_polygons(painter, map, stats);
  draw_lane_boundaries(painter, map, flags, stats);
  if (options_.draw_stop_lines) draw_stop_lines(painter, map, stats);
  draw_crosswalks(painter, map, stats);
}

cv::Mat MapRasterizer::render_rows(const VectorMap& map, const BevCanvas& canvas, const RenderFlags& flags,
                                   const cv::Mat& outside, cv::Range rows) const {
  TBV_CHECK(outside.type() == CV_8UC3 && outside.size() == canvas.cv_size(), "render_rows",
            "the outside raster must be CV_8UC3 of the canvas size (type {}, {}x{})", outside.type(),
            outside.cols, outside.rows);
  rows = cv::Range(std::clamp(rows.start, 0, canvas.size_px()), std::clamp(rows.end, 0, canvas.size_px()));
  if (!options_.anti_alias) return render(map, canvas, flags);
  cv::Mat image = outside.clone();
  if (rows.empty()) return image;
  image.rowRange(rows).setTo(cv::Scalar::all(0));
  BevPainter painter(image, canvas, EdgeMode::AntiAliased, rows);
  draw_layers(painter, map, flags, nullptr);
  return image;
}

cv::Mat MapRasterizer::render_rows(const LocalMap& local, const BevCanvas& canvas, const cv::Mat& outside,
                                   cv::Range rows) const {
  RenderFlags flags;
  const VectorMap map = vector_map_of(local, &flags);
  return render_rows(map, canvas, flags, outside, rows);
}

cv::Range MapRasterizer::redraw_rows(const LocalMap& local, const BevCanvas& canvas, cv::Mat& image,
                                     cv::Range rows) const {
  TBV_CHECK(image.type() == CV_8UC3 && image.size() == canvas.cv_size(), "redraw_rows",
            "the raster must be CV_8UC3 of the canvas size (type {}, {}x{})", image.type(), image.cols,
            image.rows);
  RenderFlags flags;
  const VectorMap map = vector_map_of(local, &flags);
  if (!options_.anti_alias) {
    render(map, canvas, flags).copyTo(image);
    return cv::Range(0, canvas.size_px());
  }
  rows = cv::Range(std::clamp(rows.start, 0, canvas.size_px()), std::clamp(rows.end, 0, canvas.size_px()));
  if (rows.empty()) return rows;
  image.rowRange(rows).setTo(cv::Scalar::all(0));
  BevPainter painter(image, canvas, EdgeMode::AntiAliased, rows);
  draw_layers(painter, map, flags, nullptr);
  return rows;
}

cv::Mat MapRasterizer::render(const LocalMap& local, const BevCanvas& canvas, RasterStats* stats) const {
  RenderFlags flags;
  const VectorMap map = vector_map_of(local, &flags);
  return render(map, canvas, flags, stats);
}

VectorMap vector_map_of(const LocalMap& local, RenderFlags* flags) {
  VectorMap map;
  map.lane_segments.reserve(local.lanes.size());
  for (const LocalLane& lane : local.lanes) {
    map.lane_segments.push_back(lane.lane);
    if (flags != nullptr && (!lane.render_left || !lane.render_right))
      (*flags)[lane.lane.id] = LaneRenderFlags{lane.render_left, lane.render_right};
  }
  for (const LocalCrossing& crossing : local.crossings) map.pedestrian_crossings.push_back(crossing.crossing);
  map.drivable_areas = local.drivable_areas;
  map.reindex();
  return map;
}

void MapRasterizer::draw_drivable_areas(BevPainter& painter, const VectorMap& map, RasterStats* stats) const {
  std::vector<Polyline2> rings;
  rings.reserve(map.drivable_areas.size());
  for (const DrivableArea& area : map.drivable_areas) rings.push_back(to_xy(area.boundary));
  count(stats, &RasterStats::drivable_areas, painter.fill_polygons(rings, bev_colour::kDrivableArea));
}

void MapRasterizer::draw_lane_polygons(BevPainter& painter, const VectorMap& map, RasterStats* stats) const {
  // One shape for all lanes: neighbours share their boundary edge, and drawing them one by one
  // would leave a half-blended seam there (visible where a perturbation hides the boundary).
  std::vector<Polyline2> rings;
  rings.reserve(map.lane_segments.size());
  for (const LaneSegment& lane : map.lane_segments) rings.push_back(lane.polygon());
  count(stats, &RasterStats::lane_polygons, painter.fill_polygons(rings, bev_colour::kLanePolygon));
}

void MapRasterizer::draw_lane_boundaries(BevPainter& painter, const VectorMap& map, const RenderFlags& flags,
                                         RasterStats* stats) const {
  for (const LaneSegment& lane : map.lane_segments) {
    const LaneRenderFlags lane_flags = flags_of(flags, lane.id);
    if (lane_flags.right)
      count(stats, &RasterStats::boundary_strokes,
            draw_boundary(painter, lane.right_boundary, lane.right_mark, BoundarySide::Right));
    if (lane_flags.left)
      count(stats, &RasterStats::boundary_strokes,
            draw_boundary(painter, lane.left_boundary, lane.left_mark, BoundarySide::Left));
  }
}

int MapRasterizer::draw_boundary(BevPainter& painter, const Polyline3& boundary, LaneMarkType type,
                                 BoundarySide side) const {
  const BevCanvas& canvas = painter.canvas();
  if (boundary.size() < 2) return 0;
  const Polyline2 line = resample_by_arc_length(to_xy(boundary), options_.boundary_samples);
  const std::vector<MarkStroke> strokes = mark_strokes(type, side);
  const bool is_double_mark = strokes.size() > 1;
  const double thickness =
      width_px(is_double_mark ? options_.double_line_width_m : options_.line_width_m, canvas);
  const Rgb colour = bev_mark_colour(type);
  int drawn = 0;
  for (const MarkStroke& stroke : strokes) {
    const Polyline2 copy = stroke.offset_side == 0
                               ? line
                               : offset_polyline(line, stroke.offset_side * options_.double_line_offset_m);
    bool reached = false;
    if (stroke.pattern == StrokePattern::Solid) {
      reached = painter.stroke_polyline(copy, colour, thickness);
    } else {
      // Round caps add half the width at each end: trim so the painted dash is dash_length_m.
      const double cap_m = 0.5 * thickness * canvas.resolution();
      for (const Polyline2& dash : dash_pieces(copy, options_.dash_length_m, options_.dash_gap_m, cap_m))
        reached = painter.stroke_polyline(dash, colour, thickness) || reached;
    }
    drawn += reached ? 1 : 0;
  }
  return drawn;
}

void MapRasterizer::draw_stop_lines(BevPainter& painter, const VectorMap& map, RasterStats* stats) const {
  const double thickness = width_px(options_.stop_line_width_m, painter.canvas());
  for (const LaneSegment& lane : map.lane_segments) {
    if (!lane.is_intersection || lane.right_boundary.empty() || lane.left_boundary.empty()) continue;
    const Polyline2 stop_line = {lane.right_boundary.front().head<2>(), lane.left_boundary.front().head<2>()};
    if (painter.stroke_polyline(stop_line, bev_colour::kStopLine, thickness))
      count(stats, &RasterStats::stop_lines);
  }
}

void MapRasterizer::draw_crosswalks(BevPainter& painter, const VectorMap& map, RasterStats* stats) const {
  for (const PedestrianCrossing& crossing : map.pedestrian_crossings) {
    const auto rectangle =
        fit_crosswalk_rectangle({crossing.edge1[0].head<2>(), crossing.edge1[1].head<2>()},
                                {crossing.edge2[0].head<2>(), crossing.edge2[1].head<2>()});
    if (!rectangle) {
      spdlog::warn("crosswalk {}: no rectangle fits its edges; not drawn", crossing.id);
      count(stats, &RasterStats::crosswalks_unfit);
      continue;
    }
    // Cheap reject before generating stripes.
    const BevCanvas& canvas = painter.canvas();
    Polyline2 outline = {rectangle->v0, rectangle->v1, rectangle->v3, rectangle->v2};
    Polyline2 probe(outline.size());
    std::transform(outline.begin(), outline.end(), probe.begin(),
                   [&](const auto& p) { return canvas.city_to_pixel(p); });
    const double hi = canvas.size_px() + 1.0;
    const bool misses =
        std::all_of(probe.begin(), probe.end(), [&](const auto& p) { return p.x() < -2.0; }) ||
        std::all_of(probe.begin(), probe.end(), [&](const auto& p) { return p.x() > hi; }) ||
        std::all_of(probe.begin(), probe.end(), [&](const auto& p) { return p.y() < -2.0; }) ||
        std::all_of(probe.begin(), probe.end(), [&](const auto& p) { return p.y() > hi; });
    if (misses) continue;
    // The striped area in gray, then the white stripes on top: adjacent stripes blend with each
    // other along their shared edge instead of with the layer underneath.
    std::vector<Polyline2> gray, white;
    for (const CrosswalkStripe& stripe : crosswalk_stripes(*rectangle, options_.crosswalk_stripe_m)) {
      (stripe.white ? white : gray).emplace_back(stripe.corners.begin(), stripe.corners.end());
    }
    if (white.empty() && gray.empty()) continue;
    if (painter.edges() == EdgeMode::AntiAliased) {
      gray.insert(gray.end(), white.begin(), white.end());
    }
    const bool reached = painter.fill_polygons(gray, bev_colour::kCrosswalkGray) > 0;
    painter.fill_polygons(white, bev_colour::kCrosswalkWhite);
    if (reached) count(stats, &RasterStats::crosswalks);
  }
}

cv::Mat render_map_raster(const VectorMap& map, const BevCanvas& canvas, const RenderFlags& flags,
                          const MapRasterOptions& options) {
  return MapRasterizer(options).render(map, canvas, flags);
}

}  // namespace tbv
