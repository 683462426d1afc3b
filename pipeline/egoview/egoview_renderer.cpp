#include "egoview/egoview_renderer.h"

#include <algorithm>
#include <array>
#include <bit>
#include <cstdint>
#include <vector>

#include "egoview/ego_geometry.h"
#include "egoview/triangle_raster.h"
#include "render/stroke_geometry.h"

namespace tbv {
namespace {

/// Lifts city-xy triangles onto the ground and moves them into the camera frame, culling those
/// entirely outside one plane of the view frustum (the four image sides and the near plane).
class Lifter {
 public:
  Lifter(const EgoViewScene& scene, const EgoViewOptions& options)
      : heights_(scene_heights(scene)),
        camera_SE3_city_(scene.camera.camera_SE3_ego() * scene.city_SE3_ego.inverse()),
        max_edge_(options.max_edge_m) {
    const PinholeCamera& k = scene.camera;
    const double w = k.width(), h = k.height();
    // Inside when n . p >= offset; pixel edges at u = -0.5 and u = W - 0.5 (K coordinates).
    planes_[0] = {Eigen::Vector3d(k.fx(), 0, k.cx() + 0.5).normalized(), 0.0};
    planes_[1] = {Eigen::Vector3d(-k.fx(), 0, w - 0.5 - k.cx()).normalized(), 0.0};
    planes_[2] = {Eigen::Vector3d(0, k.fy(), k.cy() + 0.5).normalized(), 0.0};
    planes_[3] = {Eigen::Vector3d(0, -k.fy(), h - 0.5 - k.cy()).normalized(), 0.0};
    planes_[4] = {Eigen::Vector3d(0, 0, 1), options.near_plane_m};
  }

  /// Subdivides (to the options' max edge, or `max_edge` when given), lifts, culls and appends.
  void add(const Triangle2& t, std::vector<CameraTriangle>& out, double max_edge = -1.0) const {
    // The corners decide for the whole triangle only with a margin: its subdivided interior
    // follows the ground and may leave the corners' plane by the ground's bulge.
    if (outside(lift(t), kCoarseMarginM)) return;
    for (const Triangle2& s : subdivide(t, max_edge > 0.0 ? max_edge : max_edge_)) {
      const CameraTriangle c = lift(s);
      if (!outside(c, 0.0)) out.push_back(c);
    }
  }

 private:
  static constexpr double kCoarseMarginM = 2.0;
  struct Plane {
    Eigen::Vector3d n;
    double offset = 0.0;
  };

  CameraTriangle lift(const Triangle2& t) const {
    CameraTriangle c;
    for (int i = 0; i < 3; ++i) c[i] = lift(t[i]);
    return c;
  }

  /// A ground point in the camera frame. Subdivided triangles share their vertices bit for bit
  /// (each about six times), so the last lifts are kept in a small direct-mapped table keyed by
  /// the coordinates' bits: a hit returns the very value computed before.
  Eigen::Vector3d lift(const Eigen::Vector2d& xy) const {
    const auto bx = std::bit_cast<std::uint64_t>(xy.x()), by = std::bit_cast<std::uint64_t>(xy.y());
    const std::uint64_t mixed = bx * 0x9E3779B97F4A7C15ull ^ by * 0xC2B2AE3D27D4EB4Full;
    LiftedPoint& slot = lifted_[static_cast<std::size_t>(mixed >> (64 - kLiftTableBits))];
    if (slot.used && slot.x_bits == bx && slot.y_bits == by) return slot.camera;
    slot = {true, bx, by, camera_SE3_city_ * Eigen::Vector3d(xy.x(), xy.y(), heights_.at(xy.x(), xy.y()))};
    return slot.camera;
  }

  bool outside(const CameraTriangle& t, double margin) const {
    for (const Plane& plane : planes_) {
      if (std::all_of(t.begin(), t.end(),
                      [&](const Eigen::Vector3d& p) { return plane.n.dot(p) < plane.offset - margin; }))
        return true;
    }
    return false;
  }

  static constexpr int kLiftTableBits = 13;
  struct LiftedPoint {
    bool used = false;
    std::uint64_t x_bits = 0, y_bits = 0;
    Eigen::Vector3d camera = Eigen::Vector3d::Zero();
  };

  GroundHeights heights_;
  SE3 camera_SE3_city_;
  double max_edge_;
  std::array<Plane, 5> planes_;
  // A cache only (one Lifter per entities() call, one thread), hence mutable.
  mutable std::vector<LiftedPoint> lifted_ = std::vector<LiftedPoint>(std::size_t{1} << kLiftTableBits);
};

/// Collects the painter calls (entities) in order.
struct Painter {
  const Lifter& lifter;
  std::vector<EgoEntity>& out;

  void fill(EgoLayer layer, std::vector<CameraTriangle> triangles, Rgb colour) {
    out.push_back({layer, colour, std::move(triangles)});
  }
};

void draw_drivable_areas(Painter& painter, const LocalMap& local, const EgoViewScene& scene, double range) {
  const Eigen::Vector2d ego = scene.city_SE3_ego.translation().head<2>();
  const Eigen::Vector2d lo = ego - Eigen::Vector2d::Constant(range),
                        hi = ego + Eigen::Vector2d::Constant(range);
  for (const DrivableArea& area : local.drivable_areas) {
    std::vector<CameraTriangle> tris;
    for (const Triangle2& t : triangulate_polygon(area.polygon()))
      for (const Triangle2& c : clip_triangle_to_box(t, lo, hi)) painter.lifter.add(c, tris);
    painter.fill(EgoLayer::drivable_area, std::move(tris), ego_colour::kDrivableArea);
  }
}

void draw_lane_polygons(Painter& painter, const LocalMap& local, const EgoViewScene& scene, double range) {
  // Clipped to the same box as the drivable area: bounds the subdivision of a lane with a
  // corrupt far-away vertex.
  const Eigen::Vector2d ego = scene.city_SE3_ego.translation().head<2>();
  const Eigen::Vector2d lo = ego - Eigen::Vector2d::Constant(range),
                        hi = ego + Eigen::Vector2d::Constant(range);
  for (const LocalLane& lane : local.lanes) {
    std::vector<CameraTriangle> tris;
    for (const Triangle2& t : triangulate_polygon(lane.lane.polygon()))
      for (const Triangle2& c : clip_triangle_to_box(t, lo, hi)) painter.lifter.add(c, tris);
    painter.fill(EgoLayer::lane_polygon, std::move(tris), ego_colour::kLanePolygon);
  }
}

/// Longer entities are corrupt input (AV2 lane segments and crossings are tens of metres); they
/// are skipped so that densifying them cannot exhaust memory.
constexpr double kMaxEntityLengthM = 1000.0;

void draw_boundary(Painter& painter, const Polyline3& boundary, LaneMarkType type, BoundarySide side,
                   const EgoViewOptions& o) {
  if (boundary.size() < 2) return;
  const Polyline2 line = resample_by_arc_length(to_xy(boundary), o.boundary_samples);
  if (!(polyline_length(line) <= kMaxEntityLengthM)) return;
  std::vector<CameraTriangle> tris;
  for (const MarkStroke& stroke : mark_strokes(type, side)) {
    const Polyline2 copy =
        stroke.offset_side == 0 ? line : offset_polyline(line, stroke.offset_side * o.double_line_offset_m);
    std::vector<Polyline2> pieces;
    if (stroke.pattern == StrokePattern::Solid) {
      pieces.push_back(copy);
    } else {
      pieces = dash_pieces(copy, o.dash_length_m, o.dash_gap_m);
    }
    // Ribbons are already densified along the line; across it they are one line width wide.
    for (const Polyline2& piece : pieces)
      for (const Triangle2& t : ribbon(piece, o.line_width_m, o.line_step_m))
        painter.lifter.add(t, tris, 1e9);
  }
  painter.fill(EgoLayer::lane_boundary, std::move(tris), ego_mark_colour(type));
}

void draw_lane_boundaries(Painter& painter, const LocalMap& local, const EgoViewOptions& o) {
  for (const LocalLane& lane : local.lanes) {
    if (lane.render_right)
      draw_boundary(painter, lane.lane.right_boundary, lane.lane.right_mark, BoundarySide::Right, o);
    if (lane.render_left)
      draw_boundary(painter, lane.lane.left_boundary, lane.lane.left_mark, BoundarySide::Left, o);
  }
}

void draw_crosswalks(Painter& painter, const LocalMap& local, const EgoViewOptions& o) {
  for (const LocalCrossing& lc : local.crossings) {
    const PedestrianCrossing& c = lc.crossing;
    const auto rectangle = fit_crosswalk_rectangle({c.edge1[0].head<2>(), c.edge1[1].head<2>()},
                                                   {c.edge2[0].head<2>(), c.edge2[1].head<2>()});
    if (!rectangle || !(rectangle->length() <= kMaxEntityLengthM) ||
        !((rectangle->v2 - rectangle->v0).norm() <= kMaxEntityLengthM))
      continue;
    std::vector<CameraTriangle> gray, white;
    for (const CrosswalkStripe& s : crosswalk_stripes(*rectangle, o.crosswalk_stripe_m)) {
      auto& out = s.white ? white : gray;
      painter.lifter.add({s.corners[0], s.corners[1], s.corners[2]}, out);
      painter.lifter.add({s.corners[0], s.corners[2], s.corners[3]}, out);
    }
    painter.fill(EgoLayer::crosswalk, std::move(gray), ego_colour::kCrosswalkGray);
    painter.fill(EgoLayer::crosswalk, std::move(white), ego_colour::kCrosswalkWhite);
  }
}

}  // namespace

Rgb ego_mark_colour(LaneMarkType type) {
  switch (mark_color(type)) {
    case MarkColor::White: return ego_colour::kWhite;
    case MarkColor::Yellow: return ego_colour::kYellow;
    case MarkColor::Blue: return ego_colour::kBlue;
    case MarkColor::Implicit: return ego_colour::kRed;
  }
  return ego_colour::kRed;
}

OcclusionTest occlusion_test(const EgoViewScene& scene, const EgoViewOptions& options) {
  OcclusionTest test;
  test.depth = options.occlusion ? scene.depth : nullptr;
  test.slack_m = options.slack_m;
  test.slack_min_range_m = options.slack_min_range_m;
  test.draw_without_depth = options.draw_without_depth;
  return test;
}

GroundHeights scene_heights(const EgoViewScene& scene) {
  return GroundHeights{scene.ground, scene.city_SE3_ego.translation().z()};
}

EgoViewRenderer::EgoViewRenderer(EgoViewOptions options) : options_(std::move(options)) {}

std::vector<EgoEntity> EgoViewRenderer::entities(const LocalMap& local, const EgoViewScene& scene) const {
  const Lifter lifter(scene, options_);
  std::vector<EgoEntity> out;
  Painter painter{lifter, out};
  draw_drivable_areas(painter, local, scene, options_.drivable_area_range_m);
  draw_lane_polygons(painter, local, scene, options_.drivable_area_range_m);
  draw_lane_boundaries(painter, local, options_);
  draw_crosswalks(painter, local, options_);
  return out;
}

EgoRendering EgoViewRenderer::render_base(const LocalMap& local, const EgoViewScene& scene,
                                          EgoRenderStats* stats) const {
  EgoCanvas canvas(scene.camera, options_.near_plane_m, occlusion_test(scene, options_));
  EgoRendering out;
  out.entities = entities(local, scene);
  out.projected.reserve(out.entities.size());
  EgoRenderStats local_stats;
  std::vector<Rgb> colours;
  for (const EgoEntity& e : out.entities) {
    local_stats.triangles += static_cast<long>(e.triangles.size());
    out.projected.push_back(canvas.project(e.triangles));
    colours.push_back(e.colour);
  }
  std::vector<const ProjectedEntity*> calls;
  for (const ProjectedEntity& p : out.projected) calls.push_back(&p);
  const std::vector<long> painted_by_call = canvas.paint_all(calls, colours);
  for (std::size_t i = 0; i < out.entities.size(); ++i) {
    const EgoEntity& e = out.entities[i];
    const long painted = painted_by_call[i];
    switch (e.layer) {
      case EgoLayer::drivable_area: local_stats.drivable_area_px += painted; break;
      case EgoLayer::lane_polygon: local_stats.lane_polygon_px += painted; break;
      case EgoLayer::lane_boundary: local_stats.boundary_px += painted; break;
      case EgoLayer::crosswalk: local_stats.crosswalk_px += painted; break;
    }
  }
  if (stats != nullptr) *stats = local_stats;
  out.image = canvas.image();
  return out;
}

cv::Mat EgoViewRenderer::render(const LocalMap& local, const EgoViewScene& scene,
                                EgoRenderStats* stats) const {
  return render_base(local, scene, stats).image;
}

cv::Mat EgoViewRenderer::render_variant(const EgoRendering& base, const LocalMap& variant,
                                        const EgoViewScene& scene) const {
  const std::vector<EgoEntity> calls = entities(variant, scene);
  const std::size_t nb = base.entities.size(), nv = calls.size();
  std::size_t prefix = 0;
  while (prefix < nb && prefix < nv && base.entities[prefix] == calls[prefix]) ++prefix;
  std::size_t suffix = 0;
  while (suffix < nb - prefix && suffix < nv - prefix &&
         base.entities[nb - 1 - suffix] == calls[nv - 1 - suffix])
    ++suffix;
  EgoCanvas canvas(scene.camera, options_.near_plane_m, occlusion_test(scene, options_));
  std::vector<ProjectedEntity> middle;
  cv::Rect dirty;
  for (std::size_t i = prefix; i < nb - suffix; ++i) dirty |= base.projected[i].bounds;
  for (std::size_t i = prefix; i < nv - suffix; ++i) {
    middle.push_back(canvas.project(calls[i].triangles));
    dirty |= middle.back().bounds;
  }
  if (dirty.empty()) return base.image.clone();
  base.image.copyTo(canvas.image());
  canvas.image()(dirty).setTo(cv::Scalar(0, 0, 0));
  canvas.set_scissor(dirty);
  std::vector<const ProjectedEntity*> order;
  std::vector<Rgb> colours;
  for (std::size_t i = 0; i < prefix; ++i) {
    order.push_back(&base.projected[i]);
    colours.push_back(base.entities[i].colour);
  }
  for (std::size_t i = prefix; i < nv - suffix; ++i) {
    order.push_back(&middle[i - prefix]);
    colours.push_back(calls[i].colour);
  }
  for (std::size_t i = nb - suffix; i < nb; ++i) {
    order.push_back(&base.projected[i]);
    colours.push_back(base.entities[i].colour);
  }
  canvas.paint_all(order, colours);
  return canvas.image();
}

}  // namespace tbv
