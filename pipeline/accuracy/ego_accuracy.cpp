#include "accuracy/ego_accuracy.h"

#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <optional>
#include <unordered_map>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "egoview/egoview_renderer.h"  // the ego palette only (header constants, nothing linked)
#include "formats/feather.h"
#include "formats/image_io.h"
#include "geometry/polygon.h"
#include "geometry/polyline.h"
#include "map/ground_raster.h"
#include "map/vector_map.h"
#include "sim/ground_surface.h"
#include "sim/sensor_rig.h"
#include "sim/sim_scene.h"
#include "sim/world_texture.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

// ------------------------------------------------------------------------------ the truth world
namespace {

using sim::RayHit;
using sim::SimScene;
using sim::WorldTexture;

bool same_colour(const cv::Vec3b& p, const Rgb& c) {
  return p[0] == c.r && p[1] == c.g && p[2] == c.b;
}

enum class MarkKind { None, Line, Crosswalk, Either };

/// The kind of paint a rendered pixel claims (red = NONE / UNKNOWN boundaries claims none).
MarkKind rendered_kind(const cv::Vec3b& p) {
  if (same_colour(p, ego_colour::kWhite)) return MarkKind::Either;  // == kCrosswalkWhite
  if (same_colour(p, ego_colour::kYellow) || same_colour(p, ego_colour::kBlue)) return MarkKind::Line;
  if (same_colour(p, ego_colour::kCrosswalkGray)) return MarkKind::Crosswalk;
  return MarkKind::None;
}

struct Quad {
  std::int64_t id = 0;
  Polyline2 ring;  // edge1[0], edge1[1], edge2[1], edge2[0]
  std::array<Eigen::Vector2d, 4> corners;
};

struct Segment {
  Eigen::Vector2d a, b;
  double half_width = 0;
  bool solid = true;
  bool white = true;
};

/// Where the world is painted, by kind: lane-line strokes (dash-insensitive), stop lines and
/// crosswalk quads, with a 2 m grid over the stroke segments.
class PaintKinds {
 public:
  PaintKinds(const WorldTexture& texture, std::vector<Quad> quads) : quads_(std::move(quads)) {
    const Eigen::Vector3f white = texture.params().white_paint;
    for (const sim::PaintStroke& s : texture.paint().strokes)
      for (std::size_t i = 0; i + 1 < s.line.size(); ++i)
        segments_.push_back(
            {s.line[i], s.line[i + 1], s.half_width_m, !s.dashed, (s.color - white).norm() < 1.0f});
    for (const sim::PaintPolygon& p : texture.paint().polygons)
      if (p.source.rfind("stop_line:", 0) == 0) stop_lines_.push_back(p.ring);
    for (std::uint32_t k = 0; k < segments_.size(); ++k) {
      const Segment& s = segments_[k];
      const double pad = s.half_width + kMaxMarginM;
      const Eigen::Vector2d lo = s.a.cwiseMin(s.b).array() - pad, hi = s.a.cwiseMax(s.b).array() + pad;
      for (long cy = cell(lo.y()); cy <= cell(hi.y()); ++cy)
        for (long cx = cell(lo.x()); cx <= cell(hi.x()); ++cx) grid_[key(cx, cy)].push_back(k);
    }
  }

  /// Within the half width (+ margin) of a lane-line stroke; `solid_only` / `white_only` filter.
  bool on_line(const Eigen::Vector2d& p, double margin = 0.0, bool solid_only = false,
               bool white_only = false) const {
    const auto it = grid_.find(key(cell(p.x()), cell(p.y())));
    if (it == grid_.end()) return false;
    for (std::uint32_t k : it->second) {
      const Segment& s = segments_[k];
      if ((solid_only && !s.solid) || (white_only && !s.white)) continue;
      const Eigen::Vector2d d = s.b - s.a;
      const double len2 = d.squaredNorm();
      const double t = len2 > 0 ? std::clamp((p - s.a).dot(d) / len2, 0.0, 1.0) : 0.0;
      if ((p - (s.a + t * d)).norm() <= s.half_width + margin) return true;
    }
    return false;
  }
  bool on_stop_line(const Eigen::Vector2d& p) const {
    return std::any_of(stop_lines_.begin(), stop_lines_.end(),
                       [&](const Polyline2& r) { return point_in_polygon(p, r); });
  }
  const Quad* crosswalk_at(const Eigen::Vector2d& p) const {
    for (const Quad& q : quads_)
      if (point_in_polygon(p, q.ring)) return &q;
    return nullptr;
  }
  bool matches(MarkKind kind, const Eigen::Vector2d& p) const {
    const bool line = kind != MarkKind::Crosswalk && (on_line(p) || on_stop_line(p));
    return line || (kind != MarkKind::Line && crosswalk_at(p) != nullptr);
  }
  const std::vector<Quad>& quads() const { return quads_; }
  static constexpr double kMaxMarginM = 0.5;

 private:
  static constexpr double kCell = 2.0;
  static long cell(double v) { return static_cast<long>(std::floor(v / kCell)); }
  static std::int64_t key(long cx, long cy) {
    return (static_cast<std::int64_t>(cx) << 32) ^ (cy & 0xffffffffll);
  }
  std::vector<Segment> segments_;
  std::vector<Polyline2> stop_lines_;
  std::vector<Quad> quads_;
  std::unordered_map<std::int64_t, std::vector<std::uint32_t>> grid_;
};

sim::HeightGrid true_ground(const json& truth, const fs::path& truth_dir) {
  const json& g = truth.at("ground");
  if (g.contains("type") && g.at("type") == "raster")
    return sim::grid_from_raster(GroundRaster::load(truth_dir / g.at("file").get<std::string>(),
                                                    truth_dir / g.at("sim2_file").get<std::string>()));
  // Procedural: the analytic height at the vertices of the grid the simulator triangulated
  // (truth.json ground_mesh), float32 as sample_analytic stores it.
  const sim::AnalyticGround analytic(g.get<sim::AnalyticGroundParams>());
  const json& m = truth.at("ground_mesh");
  sim::HeightGrid grid;
  grid.x0 = m.at("x0_m");
  grid.y0 = m.at("y0_m");
  grid.res = m.at("res_m");
  grid.rows = m.at("rows");
  grid.cols = m.at("cols");
  grid.z.resize(grid.rows * grid.cols);
  oneapi::tbb::parallel_for(std::size_t{0}, grid.rows, [&](std::size_t r) {
    for (std::size_t c = 0; c < grid.cols; ++c) {
      const Eigen::Vector2d p = grid.vertex_xy(r, c);
      grid.z[r * grid.cols + c] = static_cast<float>(analytic.height(p.x(), p.y()));
    }
  });
  return grid;
}

std::vector<sim::SimBox> true_boxes(const json& truth) {
  std::vector<sim::SimBox> boxes;
  for (const json& b : truth.at("boxes")) {
    sim::SimBox box;
    for (int k = 0; k < 3; ++k) {
      box.min_corner[k] = b.at("min").at(static_cast<std::size_t>(k)).get<double>();
      box.max_corner[k] = b.at("max").at(static_cast<std::size_t>(k)).get<double>();
    }
    box.label = b.value("label", "parked_car");
    boxes.push_back(box);
  }
  return boxes;
}

sim::SimCamera true_camera(const json& truth, const std::string& name, const fs::path& where) {
  for (const json& c : truth.at("cameras"))
    if (c.at("name") == name) return sim::camera_from_json(c);
  fail(where.string(), "no camera '{}' in the truth", name);
}

bool same_polygon(const Polyline2& a, const Polyline2& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if ((a[i] - b[i]).norm() > 1e-3) return false;
  return true;
}

/// The log map's crossings whose truth paint is exactly the bars of their edges (crossings
/// erased or edited in the world are left out: their quad is not the world's).
std::vector<Quad> true_crosswalks(const fs::path& log_dir, const WorldTexture& texture) {
  fs::path map_file;
  for (const auto& e : fs::directory_iterator(log_dir / "map"))
    if (e.path().filename().string().rfind("log_map_archive_", 0) == 0) map_file = e.path();
  TBV_CHECK(!map_file.empty(), (log_dir / "map").string(), "no log_map_archive_*.json");
  const VectorMap map = VectorMap::load_file(map_file);
  std::map<std::string, std::vector<const sim::PaintPolygon*>> bars_by_source;
  for (const sim::PaintPolygon& p : texture.paint().polygons) bars_by_source[p.source].push_back(&p);
  std::vector<Quad> quads;
  for (const PedestrianCrossing& pc : map.pedestrian_crossings) {
    const std::string source = fmt::format("crosswalk:{}", pc.id);
    const auto expected =
        sim::crosswalk_bars(pc.edge1[0].head<2>(), pc.edge1[1].head<2>(), pc.edge2[0].head<2>(),
                            pc.edge2[1].head<2>(), texture.params(), source);
    const auto it = bars_by_source.find(source);
    if (expected.empty() || it == bars_by_source.end() || it->second.size() != expected.size()) continue;
    bool same = true;
    for (std::size_t k = 0; k < expected.size(); ++k)
      same = same && same_polygon(expected[k].ring, it->second[k]->ring);
    if (!same) continue;
    Quad q;
    q.id = pc.id;
    q.ring = pc.polygon();
    for (int k = 0; k < 4; ++k) q.corners[static_cast<std::size_t>(k)] = q.ring[static_cast<std::size_t>(k)];
    quads.push_back(q);
  }
  return quads;
}

std::map<std::int64_t, SE3> true_poses(const fs::path& log_dir) {
  const feather::Table t = feather::Table::read_file(log_dir / "city_SE3_egovehicle.feather");
  const auto ts = t.values<std::int64_t>("timestamp_ns");
  const auto qw = t.doubles("qw"), qx = t.doubles("qx"), qy = t.doubles("qy"), qz = t.doubles("qz");
  const auto tx = t.doubles("tx_m"), ty = t.doubles("ty_m"), tz = t.doubles("tz_m");
  std::map<std::int64_t, SE3> poses;
  for (std::size_t i = 0; i < ts.size(); ++i)
    poses[ts[i]] = SE3::from_quaternion(qw[i], qx[i], qy[i], qz[i], tx[i], ty[i], tz[i]);
  return poses;
}

/// Where the world differs from the map on purpose (truth.json "changes", tbv-simulate
/// --changes): a rendered marking there shows the stale map, which is right, so the on-paint
/// figure leaves those ground points out. Crosswalk events: inside the polygon or within
/// kChangeMarginM of its ring; lane events: within kChangeMarginM of the polyline of their
/// change_endpoints.
class RealChangeRegions {
 public:
  static constexpr double kChangeMarginM = 1.0;

  explicit RealChangeRegions(const json& changes) {
    const auto xy = [](const json& v) {
      return Eigen::Vector2d(v.at(0).get<double>(), v.at(1).get<double>());
    };
    for (const json& e : changes) {
      Polyline2 points;
      if (e.contains("polygon")) {
        for (const json& v : e.at("polygon")) points.push_back(xy(v));
        if (points.size() >= 3) polygons_.push_back(std::move(points));
      } else if (e.contains("change_endpoints")) {
        for (const json& v : e.at("change_endpoints"))
          if (v.contains("City Coords")) points.push_back(xy(v.at("City Coords")));
        if (!points.empty()) lines_.push_back(std::move(points));
      }
    }
  }

  bool contains(const Eigen::Vector2d& p) const {
    for (const Polyline2& ring : polygons_)
      if (point_in_polygon(p, ring) || point_to_ring_distance(p, ring) <= kChangeMarginM) return true;
    for (const Polyline2& line : lines_)
      if (point_to_polyline_distance(p, line) <= kChangeMarginM) return true;
    return false;
  }
  std::size_t size() const { return polygons_.size() + lines_.size(); }

 private:
  std::vector<Polyline2> polygons_, lines_;
};

struct TruthWorld {
  std::unique_ptr<RealChangeRegions> changes;
  std::unique_ptr<WorldTexture> texture;
  std::unique_ptr<SimScene> scene;
  std::unique_ptr<PaintKinds> paint;
  sim::SimCamera camera;
  std::map<std::int64_t, SE3> poses;
};

TruthWorld load_truth_world(const fs::path& truth_dir, const fs::path& log_dir, const std::string& camera) {
  const fs::path path = truth_dir / "truth.json";
  TruthWorld w;
  try {
    const json truth = json::parse(read_file(path));
    w.texture = std::make_unique<WorldTexture>(WorldTexture::from_json(truth.at("world_texture")));
    w.scene = std::make_unique<SimScene>(true_ground(truth, truth_dir), true_boxes(truth));
    w.camera = true_camera(truth, camera, path);
    w.changes = std::make_unique<RealChangeRegions>(truth.value("changes", json::array()));
  } catch (const json::exception& e) {
    fail(path.string(), "not a simulator truth file: {}", e.what());
  }
  w.paint = std::make_unique<PaintKinds>(*w.texture, true_crosswalks(log_dir, *w.texture));
  w.poses = true_poses(log_dir);
  return w;
}

// ------------------------------------------------------------------------------ truth rays
/// What the truth ray of one pixel meets: the first box (if any) and the ground behind it.
struct TruthHit {
  bool box = false;     // the first hit is a box
  double box_t = 0;     // ... at this range
  bool ground = false;  // the ray (continued through boxes) reaches the ground
  double t = 0;         // range to the ground point
  Eigen::Vector3d point = Eigen::Vector3d::Zero(), normal = Eigen::Vector3d::UnitZ();
};

class TruthCamera {
 public:
  TruthCamera(const SimScene& scene, const sim::SimCamera& cam, const SE3& city_SE3_ego)
      : scene_(scene), cam_(cam), city_SE3_cam_(city_SE3_ego * cam.ego_SE3_cam) {}

  /// Unit city direction of the ray through pixel-index coordinates (i, j).
  Eigen::Vector3d direction(double i, double j) const {
    const Eigen::Vector3d d((i - cam_.cx) / cam_.fx, (j - cam_.cy) / cam_.fy, 1.0);
    return city_SE3_cam_.rotation() * d.normalized();
  }
  const Eigen::Vector3d& origin() const { return city_SE3_cam_.translation(); }
  /// Cosine between the ray of pixel (i, j) and the optical axis.
  double axis_cosine(double i, double j) const {
    return 1.0 / Eigen::Vector3d((i - cam_.cx) / cam_.fx, (j - cam_.cy) / cam_.fy, 1.0).norm();
  }

  TruthHit cast(double i, double j, double t_far) const {
    const Eigen::Vector3d d = direction(i, j);
    TruthHit out;
    double t_near = 0;
    for (int k = 0; k < 16; ++k) {
      const RayHit h = scene_.cast(origin(), d, t_far, t_near);
      if (!h.hit) return out;
      if (h.box < 0) {
        out.ground = true;
        out.t = h.t;
        out.point = h.point;
        out.normal = h.normal;
        return out;
      }
      if (k == 0) out.box = true, out.box_t = h.t;
      t_near = h.t + 1e-3;
    }
    return out;
  }

  /// Pixel-index coordinates of a city point; false behind the camera.
  bool project(const Eigen::Vector3d& city, Eigen::Vector2d& ij, double& range) const {
    const Eigen::Vector3d p = city_SE3_cam_.inverse() * city;
    if (p.z() <= 0.1) return false;
    ij = {cam_.fx * p.x() / p.z() + cam_.cx, cam_.fy * p.y() / p.z() + cam_.cy};
    range = p.norm();
    return true;
  }
  int width() const { return cam_.width; }
  int height() const { return cam_.height; }

 private:
  const SimScene& scene_;
  const sim::SimCamera& cam_;
  SE3 city_SE3_cam_;
};

/// Ground point of the sub-pixel ray (i, j) on the tangent plane of a hit (the footprint test).
Eigen::Vector2d on_tangent_plane(const TruthCamera& cam, const TruthHit& hit, double i, double j) {
  const Eigen::Vector3d d = cam.direction(i, j);
  const double denom = d.dot(hit.normal);
  if (std::abs(denom) < 1e-9) return hit.point.head<2>();
  const double t = (hit.point - cam.origin()).dot(hit.normal) / denom;
  return (cam.origin() + t * d).head<2>();
}

// ------------------------------------------------------------------------------ per frame
struct MarkingCounts {
  long rendered = 0;           // marking pixels measured (ground within range, no box)
  long on_kind = 0;            // same-kind paint at the pixel centre
  long on_paint_centre = 0;    // any paint as painted (dashes, bars) at the centre
  long on_kind_footprint = 0;  // same-kind paint in the 3 x 3 sub-pixel footprint
  long over_obstacle = 0;      // truth ray hits a box, ground behind within range
  long in_real_change = 0;     // ground point in a true real-change region: not measured
  void add(const MarkingCounts& o) {
    rendered += o.rendered, on_kind += o.on_kind, on_paint_centre += o.on_paint_centre;
    on_kind_footprint += o.on_kind_footprint, over_obstacle += o.over_obstacle;
    in_real_change += o.in_real_change;
  }
};

MarkingCounts measure_markings(const cv::Mat& ego, const TruthCamera& cam, const TruthWorld& w,
                               double range) {
  std::vector<MarkingCounts> rows(static_cast<std::size_t>(ego.rows));
  oneapi::tbb::parallel_for(0, ego.rows, [&](int j) {
    MarkingCounts& c = rows[static_cast<std::size_t>(j)];
    const auto* px = ego.ptr<cv::Vec3b>(j);
    for (int i = 0; i < ego.cols; ++i) {
      const MarkKind kind = rendered_kind(px[i]);
      if (kind == MarkKind::None) continue;
      const TruthHit hit = cam.cast(i, j, range);
      if (!hit.ground) continue;
      if (hit.box) {
        ++c.over_obstacle;
        continue;
      }
      const Eigen::Vector2d p = hit.point.head<2>();
      if (w.changes->contains(p)) {
        ++c.in_real_change;
        continue;
      }
      ++c.rendered;
      const bool centre = w.paint->matches(kind, p);
      c.on_kind += centre;
      c.on_paint_centre += w.texture->paint_coverage(p.x(), p.y(), 0.0) > 0.0;
      bool footprint = centre;
      for (int k = 0; k < 9 && !footprint; ++k)
        footprint =
            w.paint->matches(kind, on_tangent_plane(cam, hit, i + (k % 3 - 1) / 3.0, j + (k / 3 - 1) / 3.0));
      c.on_kind_footprint += footprint;
    }
  });
  MarkingCounts total;
  for (const MarkingCounts& c : rows) total.add(c);
  return total;
}

struct OcclusionCounts {
  long occluded = 0;  // truth: a parked car hides a solid line / crosswalk within range
  long drawn = 0;     // ... and the rendering draws a marking there anyway
  void add(const OcclusionCounts& o) { occluded += o.occluded, drawn += o.drawn; }
};

/// The image rectangle covering a box's projection (empty when behind the camera).
cv::Rect box_rect(const sim::SimBox& b, const TruthCamera& cam) {
  double u0 = 1e9, v0 = 1e9, u1 = -1e9, v1 = -1e9;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d p(k & 1 ? b.max_corner.x() : b.min_corner.x(),
                            k & 2 ? b.max_corner.y() : b.min_corner.y(),
                            k & 4 ? b.max_corner.z() : b.min_corner.z());
    Eigen::Vector2d ij;
    double r = 0;
    if (!cam.project(p, ij, r)) return {};  // a box straddling the camera plane: skipped (never near the ego)
    u0 = std::min(u0, ij.x()), v0 = std::min(v0, ij.y()), u1 = std::max(u1, ij.x()),
    v1 = std::max(v1, ij.y());
  }
  const cv::Rect image(0, 0, cam.width(), cam.height());
  const auto lo = [](double v) { return static_cast<int>(std::clamp(std::floor(v) - 1, -1e6, 1e6)); };
  return cv::Rect(cv::Point(lo(u0), lo(v0)), cv::Point(lo(u1) + 3, lo(v1) + 3)) & image;
}

/// `unoccluded`: the same frame rendered with egoview.occlusion=false (empty: the truth decides
/// what would be drawn, see the header).
OcclusionCounts measure_occlusion(const cv::Mat& ego, const cv::Mat& unoccluded, const TruthCamera& cam,
                                  const TruthWorld& w, double range, const EgoAccuracyOptions& o) {
  cv::Mat todo = cv::Mat::zeros(ego.size(), CV_8U);
  for (const sim::SimBox& b : w.scene->boxes()) {
    const cv::Rect r = box_rect(b, cam);
    if (r.area() > 0) todo(r).setTo(1);
  }
  std::vector<OcclusionCounts> rows(static_cast<std::size_t>(ego.rows));
  oneapi::tbb::parallel_for(0, ego.rows, [&](int j) {
    OcclusionCounts& c = rows[static_cast<std::size_t>(j)];
    for (int i = 0; i < ego.cols; ++i) {
      if (!todo.at<std::uint8_t>(j, i)) continue;
      if (!unoccluded.empty() && rendered_kind(unoccluded.at<cv::Vec3b>(j, i)) == MarkKind::None) continue;
      const TruthHit hit = cam.cast(i, j, unoccluded.empty() ? range : 1e4);
      if (!hit.box || !hit.ground) continue;
      if (unoccluded.empty()) {
        const Eigen::Vector2d p = hit.point.head<2>();
        if (!w.paint->on_line(p, 0.0, true) && w.paint->crosswalk_at(p) == nullptr) continue;
      } else if (hit.box_t > range) {
        continue;  // the car itself within range (what it hides may be farther)
      }
      // Depth along the optical axis scales with the ray length, so compare ray lengths scaled
      // by the ray's cosine to the axis.
      const double cos_axis = cam.axis_cosine(i, j);
      if ((hit.t - hit.box_t) * cos_axis <= o.slack_m * hit.t / o.slack_min_range_m) continue;
      ++c.occluded;
      c.drawn += rendered_kind(ego.at<cv::Vec3b>(j, i)) != MarkKind::None;
    }
  });
  OcclusionCounts total;
  for (const OcclusionCounts& c : rows) total.add(c);
  return total;
}

/// Height of the true ground at (x, y): a vertical ray through boxes onto the ground.
std::optional<double> true_height(const SimScene& scene, const Eigen::Vector2d& xy) {
  const Eigen::Vector3d origin(xy.x(), xy.y(), 1e4), down(0, 0, -1);
  double t_near = 0;
  for (int k = 0; k < 16; ++k) {
    const RayHit h = scene.cast(origin, down, 2e4, t_near);
    if (!h.hit) return std::nullopt;
    if (h.box < 0) return h.point.z();
    t_near = h.t + 1e-3;
  }
  return std::nullopt;
}

json measure_corner(const cv::Mat& ego, const TruthCamera& cam, const TruthWorld& w, const Quad& q, int k,
                    const EgoAccuracyOptions& o) {
  const Eigen::Vector2d xy = q.corners[static_cast<std::size_t>(k)];
  json out = {{"crosswalk_id", q.id}, {"corner", k}};
  const auto z = true_height(*w.scene, xy);
  Eigen::Vector2d ij;
  double range = 0;
  if (!z || !cam.project({xy.x(), xy.y(), *z}, ij, range) || range > o.max_range_m) return json();
  const int half = o.corner_window_px / 2, n = o.corner_window_px, s = o.corner_search_px;
  const int ci = static_cast<int>(std::lround(ij.x())), cj = static_cast<int>(std::lround(ij.y()));
  const cv::Rect big(ci - half - s, cj - half - s, n + 2 * s, n + 2 * s);
  if ((big & cv::Rect(0, 0, ego.cols, ego.rows)) != big) return json();
  out["range_m"] = range;
  out["imaged_px"] = {ij.x(), ij.y()};
  const TruthHit at_corner = cam.cast(ci, cj, o.max_range_m + 10);
  if (at_corner.box || !at_corner.ground || (at_corner.point.head<2>() - xy).norm() > 0.5) {
    out["status"] = "occluded";
    return out;
  }
  cv::Mat truth = cv::Mat::zeros(n, n, CV_8U), care = cv::Mat::zeros(n, n, CV_8U), near_line = care.clone();
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c) {
      const TruthHit h = cam.cast(ci - half + c, cj - half + r, o.max_range_m + 50);
      if (h.box || !h.ground) continue;
      const Eigen::Vector2d p = h.point.head<2>();
      // Any crossing, not only this one: the rendered mask has every crossing's pixels, and real
      // maps have adjacent or overlapping crossings.
      const bool inside = point_in_polygon(p, q.ring) || w.paint->crosswalk_at(p) != nullptr;
      truth.at<std::uint8_t>(r, c) = inside ? 255 : 0;
      care.at<std::uint8_t>(r, c) = 255;
      near_line.at<std::uint8_t>(r, c) = !inside && w.paint->on_line(p, 0.0, false, true) ? 255 : 0;
    }
  // Rendered white lines are crosswalk-coloured: their neighbourhood (any shift tried, plus the
  // blur) is left out of the alignment.
  const int grow = s + static_cast<int>(std::ceil(2 * o.corner_blur_px));
  cv::dilate(near_line, near_line,
             cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * grow + 1, 2 * grow + 1)));
  care.setTo(0, near_line);
  cv::Mat rendered(big.size(), CV_8U);
  for (int r = 0; r < big.height; ++r)
    for (int c = 0; c < big.width; ++c) {
      const MarkKind kind = rendered_kind(ego.at<cv::Vec3b>(big.y + r, big.x + c));
      rendered.at<std::uint8_t>(r, c) = kind == MarkKind::Crosswalk || kind == MarkKind::Either ? 255 : 0;
    }
  const int truth_px = cv::countNonZero(truth & care),
            rendered_px = cv::countNonZero(rendered(cv::Rect(s, s, n, n)));
  const int care_px = cv::countNonZero(care);
  if (truth_px < care_px / 10 || truth_px > care_px * 9 / 10) {
    out["status"] = "window not informative";
    return out;
  }
  if (rendered_px < truth_px / 4) {
    out["status"] = "not drawn";  // no LiDAR support there (draw_without_depth: false)
    return out;
  }
  const MaskShift shift = align_masks(rendered, truth, care, s, o.corner_blur_px);
  if (!shift.ok) {
    out["status"] = "no alignment";
    return out;
  }
  out["status"] = "ok";
  out["shift_px"] = {shift.dx, shift.dy};
  out["offset_px"] = std::hypot(shift.dx, shift.dy);
  out["cost"] = shift.cost;
  return out;
}

double ratio(long a, long b) {
  return b == 0 ? 0.0 : static_cast<double>(a) / static_cast<double>(b);
}

json marking_json(const MarkingCounts& m, const OcclusionCounts& occ) {
  return {{"marking_px", m.rendered},
          {"marking_on_paint", ratio(m.on_kind, m.rendered)},
          {"marking_on_paint_as_painted", ratio(m.on_paint_centre, m.rendered)},
          {"marking_on_paint_footprint", ratio(m.on_kind_footprint, m.rendered)},
          {"marking_over_obstacle_px", m.over_obstacle},
          {"marking_in_real_change_px", m.in_real_change},
          {"occluded_marking_px", occ.occluded},
          {"occluded_marking_drawn_px", occ.drawn},
          {"occluded_hidden_px", occ.occluded - occ.drawn},
          {"occluded_marking_drawn", ratio(occ.drawn, occ.occluded)}};
}

/// Median of a sorted, non-empty vector.
double median_of_sorted(const std::vector<double>& v) {
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

}  // namespace

json measure_ego_accuracy(const fs::path& out_root, const fs::path& truth_dir, const fs::path& log_dir,
                          const Config& config, const fs::path& unoccluded_out_root) {
  EgoAccuracyOptions options;
  options.unoccluded_out_root = unoccluded_out_root;
  options.camera = config.option<std::string>("egoview.camera");
  options.slack_m = config.option<double>("egoview.slack_m");
  options.slack_min_range_m = config.option<double>("egoview.slack_min_range_m");
  return measure_ego_accuracy(out_root, truth_dir, log_dir, options);
}

json measure_ego_accuracy(const fs::path& out_root, const fs::path& truth_dir, const fs::path& log_dir,
                          const EgoAccuracyOptions& o) {
  const std::string log_id = log_dir.filename().string();
  const fs::path ego_dir = out_root / log_id / "egoview";
  const json frames = json::parse(read_file(ego_dir / "frames.json"));
  const TruthWorld w = load_truth_world(truth_dir, log_dir, o.camera);
  json out = {{"log_id", log_id},
              {"camera", o.camera},
              {"max_range_m", o.max_range_m},
              {"occlusion_reference", o.unoccluded_out_root.empty() ? "truth" : "unoccluded rendering"},
              {"crosswalks", w.paint->quads().size()},
              {"real_changes_left_out", w.changes->size()},
              {"frames", json::array()}};
  MarkingCounts all;
  OcclusionCounts all_occ;
  std::vector<double> offsets;
  json statuses = json::object();
  for (const json& f : frames.at("frames")) {
    if (f.value("status", "") != "ok") continue;
    const std::int64_t ts = f.at("timestamp_ns"), cam_ts = f.at("camera_timestamp_ns");
    const auto pose = w.poses.find(cam_ts);
    TBV_CHECK(pose != w.poses.end(), log_dir.string(), "no true pose at the camera time {}", cam_ts);
    const cv::Mat ego = image::read_image(ego_dir / fmt::format("{}.ego_map.png", ts));
    TBV_CHECK(ego.cols == w.camera.width && ego.rows == w.camera.height && ego.type() == CV_8UC3,
              (ego_dir / fmt::format("{}.ego_map.png", ts)).string(), "not a {} x {} RGB image",
              w.camera.width, w.camera.height);
    const TruthCamera cam(*w.scene, w.camera, pose->second);
    const MarkingCounts m = measure_markings(ego, cam, w, o.max_range_m);
    cv::Mat unoccluded;
    if (!o.unoccluded_out_root.empty())
      unoccluded =
          image::read_image(o.unoccluded_out_root / log_id / "egoview" / fmt::format("{}.ego_map.png", ts));
    const OcclusionCounts occ = measure_occlusion(ego, unoccluded, cam, w, o.max_range_m, o);
    json corners = json::array();
    for (const Quad& q : w.paint->quads())
      for (int k = 0; k < 4; ++k) {
        json c = measure_corner(ego, cam, w, q, k, o);
        if (c.is_null()) continue;
        statuses[c.at("status").get<std::string>()] =
            statuses.value(c.at("status").get<std::string>(), 0) + 1;
        if (c.at("status") == "ok") offsets.push_back(c.at("offset_px"));
        corners.push_back(std::move(c));
      }
    json fj = marking_json(m, occ);
    fj["timestamp_ns"] = ts;
    fj["camera_timestamp_ns"] = cam_ts;
    fj["corners"] = std::move(corners);
    spdlog::debug("{} frame {}: markings on paint {:.3f} of {} px, occluded {} (drawn {})", log_id, ts,
                 fj["marking_on_paint"].get<double>(), m.rendered, occ.occluded, occ.drawn);
    out["frames"].push_back(std::move(fj));
    all.add(m);
    all_occ.add(occ);
  }
  json mean = marking_json(all, all_occ);
  mean["frames"] = out["frames"].size();
  mean["corners_measured"] = offsets.size();
  mean["corner_status"] = statuses;
  std::sort(offsets.begin(), offsets.end());
  mean["corner_offset_px"] = offsets.empty() ? json(nullptr) : json(median_of_sorted(offsets));
  mean["corner_offset_p90_px"] =
      offsets.empty() ? json(nullptr) : json(offsets[std::min(offsets.size() - 1, offsets.size() * 9 / 10)]);
  out["mean"] = std::move(mean);
  return out;
}

}  // namespace tbv
