#include "sim/log_simulator.h"

#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "formats/feather.h"
#include "formats/image_io.h"
#include "formats/npy.h"
#include "map/ground_raster.h"
#include "sim/sensor_rig.h"

namespace tbv::sim {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr std::int64_t kClockBase = 315966000000000000;  // AV2-like vehicle clock values

std::uint64_t seed_for(std::uint64_t seed, const std::string& purpose) {
  return hash_combine(seed, stable_hash64(purpose));
}

double unit_from(std::uint64_t h) {
  return static_cast<double>(h % 1000003) / 1000003.0;
}

json xy_json(const Eigen::Vector2d& p) {
  return {std::round(p.x() * 100) / 100, std::round(p.y() * 100) / 100};
}
json tile_json(const Eigen::Vector2d& p) {
  return {static_cast<long long>(std::floor(p.x() / 30.0)), static_cast<long long>(std::floor(p.y() / 30.0))};
}

fs::path find_one(const fs::path& dir, const std::string& prefix, const std::string& suffix) {
  std::vector<fs::path> hits;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.size() >= prefix.size() + suffix.size() && n.starts_with(prefix) && n.ends_with(suffix))
        hits.push_back(e.path());
    }
  TBV_CHECK(hits.size() == 1, dir.string(), "expected exactly one {}*{} file, found {}", prefix, suffix,
            hits.size());
  return hits.front();
}

/// Everything the sensors need to see: surface, obstacles, appearance, poses.
struct World {
  VectorMap map;
  std::optional<AnalyticGround> analytic;   // procedural mode
  std::optional<GroundRaster> real_raster;  // real-log mode
  std::vector<SimBox> boxes;
  std::unique_ptr<Trajectory> trajectory;
  const TownRoute* route = nullptr;
  Town town;
  SensorRig rig;
  std::int64_t start_ns = 0;
  double duration_s = 0;
  std::string city;
  fs::path source_log;
};

// ---------------------------------------------------------------- world edits
struct AppliedChanges {
  json events = json::array();
};

std::vector<Eigen::Vector2d> ego_positions(const World& w, const SensorSchedule& s) {
  std::vector<Eigen::Vector2d> out;
  for (auto ts : s.lidar) out.push_back(w.trajectory->pose_at(ts).translation().head<2>());
  return out;
}

double distance_to_positions(const Eigen::Vector2d& q, const std::vector<Eigen::Vector2d>& pos) {
  double d = 1e300;
  for (const auto& p : pos) d = std::min(d, (p - q).norm());
  return d;
}

LaneMarkType mark_of_source(const VectorMap& map, const std::string& source) {
  // "lane:<id>:<side>"
  const auto a = source.find(':'), b = source.find(':', a + 1);
  const std::int64_t id = std::stoll(source.substr(a + 1, b - a - 1));
  const LaneSegment* lane = map.find_lane(id);
  if (!lane) return LaneMarkType::Unknown;
  return source.compare(b + 1, 4, "left") == 0 ? lane->left_mark : lane->right_mark;
}

AppliedChanges apply_changes(const ChangeRequest& req, const World& w, const SensorSchedule& sched,
                             const TextureParams& tp, PaintSet& paint) {
  AppliedChanges out;
  const auto pos = ego_positions(w, sched);
  // Deleted crosswalks: the ones closest to the drive, so they are in view.
  std::vector<std::pair<double, const PedestrianCrossing*>> crossings;
  for (const auto& pc : w.map.pedestrian_crossings) {
    const Eigen::Vector2d c = (pc.edge1[0] + pc.edge1[1] + pc.edge2[0] + pc.edge2[1]).head<2>() / 4;
    crossings.emplace_back(distance_to_positions(c, pos), &pc);
  }
  std::sort(crossings.begin(), crossings.end(), [](auto& a, auto& b) {
    return a.first < b.first || (a.first == b.first && a.second->id < b.second->id);
  });
  for (int k = 0; k < req.delete_crosswalk && k < static_cast<int>(crossings.size()); ++k) {
    const PedestrianCrossing& pc = *crossings[static_cast<std::size_t>(k)].second;
    const std::string src = fmt::format("crosswalk:{}", pc.id);
    std::erase_if(paint.polygons, [&](const PaintPolygon& p) { return p.source == src; });
    json poly = json::array();
    for (const auto& v : pc.polygon()) poly.push_back(xy_json(v));
    const Eigen::Vector2d c = (pc.edge1[0] + pc.edge1[1] + pc.edge2[0] + pc.edge2[1]).head<2>() / 4;
    out.events.push_back({{"change_type", "delete_crosswalk"},
                          {"supercategory", "crosswalk_change"},
                          {"City Coords", xy_json(c)},
                          {"Tile Coords", tile_json(c)},
                          {"polygon", poly},
                          {"map_crosswalk_id", pc.id}});
  }
  // Inserted crosswalks: across the road ahead of the ego at a few points of the drive.
  if (req.insert_crosswalk > 0) {
    const WorldTexture da(tp,
                          [&] {
                            std::vector<Polyline2> rings;
                            for (const auto& d : w.map.drivable_areas) rings.push_back(to_xy(d.boundary));
                            return rings;
                          }(),
                          {});
    int made = 0;
    std::vector<Eigen::Vector2d> used;
    // Candidates 8 m ahead of the ego along the drive, latest sweeps first (so the new crossing
    // is approached in view), then 25 m behind the first sweep (seen by the rear cameras).
    std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> candidates;  // point, road direction
    for (std::size_t k = sched.lidar.size(); k-- > 0;) {
      const SE3 pose = w.trajectory->pose_at(sched.lidar[k]);
      const Eigen::Vector2d dir = pose.rotation().col(0).head<2>().normalized();
      candidates.emplace_back(pose.translation().head<2>() + dir * 8.0, dir);
    }
    {
      const SE3 pose = w.trajectory->pose_at(sched.lidar.front());
      const Eigen::Vector2d dir = pose.rotation().col(0).head<2>().normalized();
      candidates.emplace_back(pose.translation().head<2>() - dir * 25.0, dir);
    }
    for (const auto& [q, t] : candidates) {
      if (made >= req.insert_crosswalk) break;
      bool clear = da.is_drivable(q.x(), q.y()) && distance_to_positions(q, used) > 12.0;
      for (const auto& pc : w.map.pedestrian_crossings)
        clear = clear && ((pc.edge1[0] + pc.edge2[1]).head<2>() / 2 - q).norm() > 15.0;
      for (const auto& lane : w.map.lane_segments)
        if (lane.is_intersection && lane.left_boundary.size() > 1)
          clear = clear && distance_to_positions(q, {lane.left_boundary.front().head<2>(),
                                                     lane.left_boundary.back().head<2>()}) > 10.0;
      if (!clear) continue;
      const Eigen::Vector2d n(-t.y(), t.x());
      auto extent = [&](double sign) {
        double s = 0;
        while (s < 20.0 && da.is_drivable(q.x() + sign * n.x() * s, q.y() + sign * n.y() * s)) s += 0.05;
        return s;
      };
      const double a = extent(1.0), b = extent(-1.0);
      const Eigen::Vector2d e1a = q - t * 1.5 - n * b, e1b = q - t * 1.5 + n * a;
      const Eigen::Vector2d e2a = e1a + t * 3.0, e2b = e1b + t * 3.0;
      const std::string src = fmt::format("inserted_crosswalk:{}", made);
      auto bars = crosswalk_bars(e1a, e1b, e2a, e2b, tp, src);
      paint.polygons.insert(paint.polygons.end(), bars.begin(), bars.end());
      out.events.push_back({{"change_type", "insert_crosswalk"},
                            {"supercategory", "crosswalk_change"},
                            {"City Coords", xy_json(q)},
                            {"Tile Coords", tile_json(q)},
                            {"polygon", {xy_json(e1a), xy_json(e1b), xy_json(e2b), xy_json(e2a)}}});
      used.push_back(q);
      ++made;
    }
  }
  // Repainted / removed lines: single-line marks nearest to the drive.
  auto pick_lines = [&](int count, bool removing) {
    std::vector<std::pair<double, std::size_t>> cands;
    for (std::size_t i = 0; i < paint.strokes.size(); ++i) {
      const auto& s = paint.strokes[i];
      if (std::count(s.source.begin(), s.source.end(), ':') != 2 || s.line.size() < 2) continue;
      const LaneMarkType m = mark_of_source(w.map, s.source);
      if (!removing && m != LaneMarkType::DashedWhite && m != LaneMarkType::SolidWhite) continue;
      const Eigen::Vector2d mid = point_at_arc_length(s.line, polyline_length(s.line) / 2);
      // Dashed lines first for repainting (the classic dashed -> solid change).
      const double rank =
          distance_to_positions(mid, pos) + (!removing && m != LaneMarkType::DashedWhite ? 1000.0 : 0.0);
      cands.emplace_back(rank, i);
    }
    std::sort(cands.begin(), cands.end());
    std::vector<std::size_t> picked;
    for (int k = 0; k < count && k < static_cast<int>(cands.size()); ++k)
      picked.push_back(cands[static_cast<std::size_t>(k)].second);
    return picked;
  };
  auto line_event = [&](const PaintStroke& s, LaneMarkType before, std::string_view after) {
    out.events.push_back({{"change_type", "lane_geometry_change"},
                          {"supercategory", "lane_geometry_change"},
                          {"previous_type", std::string(to_string(before))},
                          {"new_type", std::string(after)},
                          {"source", s.source},
                          {"change_endpoints",
                           {{{"type", "start"},
                             {"City Coords", xy_json(s.line.front())},
                             {"Tile Coords", tile_json(s.line.front())}},
                            {{"type", "end"},
                             {"City Coords", xy_json(s.line.back())},
                             {"Tile Coords", tile_json(s.line.back())}}}}});
  };
  for (std::size_t i : pick_lines(req.repaint, false)) {
    PaintStroke& s = paint.strokes[i];
    const LaneMarkType m = mark_of_source(w.map, s.source);
    if (m == LaneMarkType::DashedWhite) {
      s.dashed = false;
      line_event(s, m, "SOLID_WHITE");
    } else {
      s.color = tp.yellow_paint;
      line_event(s, m, "SOLID_YELLOW");
    }
  }
  std::vector<std::size_t> removed = pick_lines(req.remove_line, true);
  std::sort(removed.rbegin(), removed.rend());
  for (std::size_t i : removed) {
    line_event(paint.strokes[i], mark_of_source(w.map, paint.strokes[i].source), "NONE");
    paint.strokes.erase(paint.strokes.begin() + static_cast<std::ptrdiff_t>(i));
  }
  return out;
}

// ---------------------------------------------------------------- world set-up
void build_procedural(const SimOptions& o, World& w) {
  w.town = build_procedural_town(o.town, o.seed);
  w.map = w.town.map;
  w.analytic = AnalyticGround(w.town.ground);
  w.boxes = w.town.boxes;
  w.rig = procedural_rig();
  std::vector<const TownRoute*> turns;
  for (const auto& r : w.town.routes)
    if (r.movement != "straight") turns.push_back(&r);
  w.route = turns[mix64(seed_for(o.seed, "route")) % turns.size()];
  w.start_ns =
      kClockBase + 1000 * static_cast<std::int64_t>(mix64(seed_for(o.seed, "clock")) % 2'000'000'000ull);
  w.duration_s = o.duration_s.value_or(o.default_duration_s);
  DriveOptions d = o.drive;
  d.cruise_speed_mps = o.cruise_speed_min_mps + (o.cruise_speed_max_mps - o.cruise_speed_min_mps) *
                                                    unit_from(mix64(seed_for(o.seed, "speed")));
  d.turn_speed_mps = std::min(d.turn_speed_mps, d.cruise_speed_mps);
  w.trajectory = std::make_unique<RouteDrive>(w.map, *w.route, *w.analytic, d, w.start_ns, w.duration_s);
  w.city = o.city;
}

void build_from_log(const SimOptions& o, World& w) {
  const fs::path dir = *o.from_log;
  w.source_log = dir;
  const fs::path map_dir = dir / "map";
  const fs::path map_file = find_one(map_dir, "log_map_archive_", ".json");
  w.map = VectorMap::load_file(map_file);
  w.real_raster =
      GroundRaster::load(find_one(map_dir, "", ".npy"), find_one(map_dir, "", "___img_Sim2_city.json"));
  auto poses = std::make_unique<LoggedPoses>(dir / "city_SE3_egovehicle.feather");
  w.start_ns = (poses->first() / 1000 + 1) * 1000;
  const double span = static_cast<double>(poses->last() - w.start_ns) * 1e-9 - 0.01;
  w.duration_s = std::min(o.duration_s.value_or(span), span);
  w.trajectory = std::move(poses);
  w.rig = rig_from_log(dir);
  const std::string name = map_file.filename().string();
  const auto p = name.find("____");
  w.city = p == std::string::npos ? o.city : name.substr(p + 4, 3);
}

// ---------------------------------------------------------------- raster + grid
struct RasterOut {
  double x0 = 0, y0 = 0;
  npy::Array array;
};

RasterOut procedural_raster(const World& w, const WorldTexture& tex, double margin) {
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (const auto& d : w.map.drivable_areas)
    for (const auto& q : d.boundary) {
      xmin = std::min(xmin, q.x());
      ymin = std::min(ymin, q.y());
      xmax = std::max(xmax, q.x());
      ymax = std::max(ymax, q.y());
    }
  RasterOut r;
  r.x0 = std::floor(xmin - margin - 1.0);
  r.y0 = std::floor(ymin - margin - 1.0);
  const auto cols = static_cast<std::size_t>(std::ceil((xmax + margin + 1.0 - r.x0) / 0.3));
  const auto rows = static_cast<std::size_t>(std::ceil((ymax + margin + 1.0 - r.y0) / 0.3));
  r.array.shape = {rows, cols};
  r.array.stored_dtype = npy::DType::Float16;
  r.array.values.assign(rows * cols, std::numeric_limits<float>::quiet_NaN());
  tbb::parallel_for(std::size_t{0}, rows, [&](std::size_t row) {
    for (std::size_t c = 0; c < cols; ++c) {
      const double x = r.x0 + (static_cast<double>(c) + 0.5) * 0.3,
                   y = r.y0 + (static_cast<double>(row) + 0.5) * 0.3;
      if (tex.drivable_signed_distance(x, y) <= margin)
        r.array.values[row * cols + c] = static_cast<float>(w.analytic->height(x, y));
    }
  });
  return r;
}

std::string sim2_json(double x0, double y0) {
  return json{{"R", {1.0, 0.0, 0.0, 1.0}}, {"t", {-x0, -y0}}, {"s", 10.0 / 3.0}}.dump();
}

void write_table(const feather::Table& t, const fs::path& path) {
  feather::write_file(t, path);
}

feather::Table pose_table(const World& w, const SensorSchedule& s) {
  std::vector<double> c[7];
  for (auto ts : s.all) {
    const SE3 pose = w.trajectory->pose_at(ts);
    Eigen::Quaterniond q = pose.quaternion().normalized();
    if (q.w() < 0) q.coeffs() *= -1.0;
    const double v[7] = {
        q.w(), q.x(), q.y(), q.z(), pose.translation().x(), pose.translation().y(), pose.translation().z()};
    for (int i = 0; i < 7; ++i) c[i].push_back(v[i]);
  }
  feather::Table t;
  t.add_column(feather::Column::int64s("timestamp_ns", s.all));
  const char* names[7] = {"qw", "qx", "qy", "qz", "tx_m", "ty_m", "tz_m"};
  for (int i = 0; i < 7; ++i) t.add_column(feather::Column::float64s(names[i], c[i]));
  add_pandas_metadata(t);
  return t;
}

feather::Table sweep_table(const std::vector<LidarPoint>& pts) {
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> in, ln;
  for (const auto& p : pts) {
    x.push_back(p.x);
    y.push_back(p.y);
    z.push_back(p.z);
    in.push_back(p.intensity);
    ln.push_back(p.laser_number);
  }
  feather::Table t;
  t.add_column(feather::Column::float16s("x", x));
  t.add_column(feather::Column::float16s("y", y));
  t.add_column(feather::Column::float16s("z", z));
  t.add_column(feather::Column::uint8s("intensity", in));
  t.add_column(feather::Column::uint8s("laser_number", ln));
  add_pandas_metadata(t);
  return t;
}

void write_orthophoto(const SimOptions& o, const World& w, const SensorSchedule& s, const WorldTexture& tex,
                      const fs::path& truth_dir, json& truth) {
  if (o.orthophoto_m_per_px <= 0 || s.all.empty()) return;
  double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
  for (auto ts : s.all) {
    const Eigen::Vector3d p = w.trajectory->pose_at(ts).translation();
    xmin = std::min(xmin, p.x());
    ymin = std::min(ymin, p.y());
    xmax = std::max(xmax, p.x());
    ymax = std::max(ymax, p.y());
  }
  const double res = o.orthophoto_m_per_px, m = o.orthophoto_margin_m;
  const double x0 = std::floor(xmin - m), y1 = std::ceil(ymax + m);
  const int W = static_cast<int>(std::ceil((xmax + m - x0) / res)),
            H = static_cast<int>(std::ceil((y1 - (ymin - m)) / res));
  cv::Mat img(H, W, CV_8UC3);
  tbb::parallel_for(0, H, [&](int v) {
    for (int u = 0; u < W; ++u) {
      const Rgb c = tex.color_at(x0 + (u + 0.5) * res, y1 - (v + 0.5) * res, res);
      for (int ch = 0; ch < 3; ++ch)
        img.ptr<std::uint8_t>(v)[3 * u + ch] =
            static_cast<std::uint8_t>(std::clamp(std::lround(c[ch]), 0L, 255L));
    }
  });
  image::write_png(truth_dir / "orthophoto.png", img, 6);
  truth["orthophoto"] = {
      {"file", "orthophoto.png"},
      {"m_per_px", res},
      {"width_px", W},
      {"height_px", H},
      {"x0_m", x0},
      {"y1_m", y1},
      {"pixel_centre",
       "pixel (u, v) centre = city (x0 + (u + 0.5) m_per_px, y1 - (v + 0.5) m_per_px), north up"},
      {"footprint_m", res}};
}

/// Renders and writes every camera image. Jobs run in time order, in windows of
/// `texture_cache_window_s`; after each window the cache drops tiles no image of the last two
/// windows used (a dropped tile comes back identical if it is needed again).
void render_cameras(const SimOptions& o, const World& w, const SensorSchedule& sched, const SimScene& scene,
                    const WorldTexture& texture, SimResult& result) {
  std::vector<std::pair<const SimCamera*, std::int64_t>> jobs;
  for (const auto& name : tbv_camera_order())
    for (auto ts : sched.cameras.at(name)) jobs.emplace_back(w.rig.find_camera(name), ts);
  std::stable_sort(jobs.begin(), jobs.end(),
                   [](const auto& a, const auto& b) { return a.second < b.second; });
  std::optional<TextureCache> cache;
  if (o.camera_texture_cache) cache.emplace(texture, o.texture_cache);
  const std::string& id = result.log_id;
  auto render_job = [&](std::size_t j) {
    const auto& [cam, ts] = jobs[j];
    const std::uint64_t noise =
        hash_combine(stable_hash64(id + "/" + cam->name), static_cast<std::uint64_t>(ts));
    const SE3 pose = w.trajectory->pose_at(ts);
    const cv::Mat img = cache ? render_camera(scene, *cache, *cam, pose, o.camera, noise)
                              : render_camera(scene, texture, *cam, pose, o.camera, noise);
    image::write_jpeg(result.log_dir / "sensors" / "cameras" / cam->name / fmt::format("{}.jpg", ts), img,
                      o.jpeg_quality);
  };
  const auto t0 = std::chrono::steady_clock::now();
  const auto window_ns = static_cast<std::int64_t>(std::max(0.05, o.texture_cache_window_s) * 1e9);
  std::uint32_t epoch = 0;
  for (std::size_t begin = 0; begin < jobs.size(); ++epoch) {
    std::size_t end = begin;
    while (end < jobs.size() && jobs[end].second - jobs[begin].second < window_ns) ++end;
    if (cache) {
      cache->set_epoch(epoch);
      if (epoch >= 2) cache->evict_unused_before(epoch - 2);
    }
    tbb::parallel_for(begin, end, render_job);
    if (cache) result.texture_cache_peak_bytes = std::max(result.texture_cache_peak_bytes, cache->bytes());
    begin = end;
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  result.camera_images = jobs.size();
  result.camera_ms_per_image = jobs.empty() ? 0 : ms / static_cast<double>(jobs.size());
  if (cache) {
    result.texture_cache_tiles_filled = cache->tiles_filled();
    spdlog::info("camera texture cache: {} tiles filled, peak {:.0f} MB ({} B per {}x{} tile)",
                 cache->tiles_filled(), static_cast<double>(result.texture_cache_peak_bytes) / (1 << 20),
                 cache->tile_bytes(), o.texture_cache.tile_texels, o.texture_cache.tile_texels);
  }
}

}  // namespace

// ---------------------------------------------------------------- public API
ChangeRequest parse_changes(const std::string& spec) {
  ChangeRequest r;
  std::stringstream ss(spec);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    const auto colon = item.find(':');
    const std::string name = item.substr(0, colon);
    int count = 1;
    if (colon != std::string::npos) {
      try {
        count = std::stoi(item.substr(colon + 1));
      } catch (const std::exception&) {
        fail("--changes", "'{}': the count is not a number", item);
      }
    }
    TBV_CHECK(count >= 0 && count <= 20, "--changes", "'{}': count must be 0..20", item);
    if (name == "delete_crosswalk")
      r.delete_crosswalk = count;
    else if (name == "insert_crosswalk")
      r.insert_crosswalk = count;
    else if (name == "repaint")
      r.repaint = count;
    else if (name == "remove_line")
      r.remove_line = count;
    else
      fail("--changes", "unknown change '{}' (delete_crosswalk, insert_crosswalk, repaint, remove_line)",
           name);
  }
  return r;
}

std::string make_log_id(std::uint64_t seed, const std::string& mode) {
  static const char kAlphabet[] = "0123456789ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz";
  std::uint64_t h = hash_combine(stable_hash64("tbv-simulate/" + mode), seed);
  std::string id;
  for (int i = 0; i < 32; ++i) {
    h = mix64(h + static_cast<std::uint64_t>(i));
    id.push_back(kAlphabet[h % 62]);
  }
  return id + "__Sim_2026";
}

void apply_config(const Config& c, SimOptions& o) {
  auto get = [&](const char* key, auto& value) {
    if (c.has(key)) value = c.get<std::decay_t<decltype(value)>>(key);
  };
  get("sim.duration_s", o.default_duration_s);
  get("sim.camera_rate_hz", o.camera_rate_hz);
  get("sim.lidar_rate_hz", o.lidar_rate_hz);
  get("sim.jpeg_quality", o.jpeg_quality);
  get("sim.city", o.city);
  get("sim.drive.cruise_speed_min_mps", o.cruise_speed_min_mps);
  get("sim.drive.cruise_speed_max_mps", o.cruise_speed_max_mps);
  get("sim.drive.turn_speed_mps", o.drive.turn_speed_mps);
  get("sim.drive.brake_mps2", o.drive.brake_mps2);
  get("sim.drive.ego_height_m", o.drive.ego_height_m);
  get("sim.drive.turn_at_fraction", o.drive.turn_at_fraction);
  get("sim.scene.radius_m", o.scene_radius_m);
  get("sim.scene.raster_margin_m", o.raster_margin_m);
  get("sim.town.parked_cars", o.town.parked_cars);
  get("sim.town.kerb_cars", o.town.kerb_cars);
  get("sim.town.segment_length_m", o.town.segment_length_m);
  get("sim.lidar.azimuth_step_deg", o.lidar.azimuth_step_deg);
  get("sim.lidar.max_range_m", o.lidar.max_range_m);
  get("sim.lidar.min_range_m", o.lidar.min_range_m);
  get("sim.camera.noise_sigma", o.camera.noise_sigma);
  get("sim.camera.gain_jitter", o.camera.gain_jitter);
  get("sim.camera.haze_distance_m", o.camera.haze_distance_m);
  get("sim.camera.draw_body", o.camera.draw_body);
  get("sim.camera.texture_cache", o.camera_texture_cache);
  get("sim.camera.texture_cache_texel_m", o.texture_cache.level0_texel_m);
  get("sim.camera.texture_cache_levels", o.texture_cache.levels);
  double max_mb = static_cast<double>(o.texture_cache.max_bytes) / (1 << 20);
  get("sim.camera.texture_cache_max_mb", max_mb);
  o.texture_cache.max_bytes = static_cast<std::size_t>(std::max(1.0, max_mb) * (1 << 20));
  get("sim.camera.texture_cache_window_s", o.texture_cache_window_s);
  get("sim.texture.line_width_m", o.texture.line_width_m);
  get("sim.texture.double_line_width_m", o.texture.double_line_width_m);
  get("sim.texture.double_line_offset_m", o.texture.double_line_offset_m);
  get("sim.texture.dash_on_m", o.texture.dash_on_m);
  get("sim.texture.dash_off_m", o.texture.dash_off_m);
  get("sim.texture.stop_line_width_m", o.texture.stop_line_width_m);
  get("sim.texture.crosswalk_bar_m", o.texture.crosswalk_bar_m);
  get("sim.texture.crosswalk_period_m", o.texture.crosswalk_period_m);
  get("sim.texture.sidewalk_width_m", o.texture.sidewalk_width_m);
  get("sim.texture.noise_amplitude", o.texture.noise_amplitude);
  get("sim.truth.orthophoto_m_per_px", o.orthophoto_m_per_px);
  get("sim.truth.orthophoto_margin_m", o.orthophoto_margin_m);
}

SimResult simulate_log(const SimOptions& o) {
  TBV_CHECK(o.jpeg_quality >= 1 && o.jpeg_quality <= 100, "--jpeg-quality", "must be 1..100, got {}",
            o.jpeg_quality);
  TBV_CHECK(o.lidar.azimuth_step_deg >= 0.05 && o.lidar.azimuth_step_deg <= 30, "--lidar-azimuth-step-deg",
            "must be 0.05..30, got {}", o.lidar.azimuth_step_deg);
  TBV_CHECK(!o.duration_s || (*o.duration_s > 0 && *o.duration_s <= 600), "--duration",
            "must be in (0, 600] s");
  const ChangeRequest changes = parse_changes(o.changes);
  World w;
  std::string mode = "procedural";
  if (o.from_log) {
    build_from_log(o, w);
    fs::path source = fs::absolute(*o.from_log).lexically_normal();
    if (source.filename().empty()) source = source.parent_path();  // "dir/" -> "dir"
    mode = "from-log:" + source.filename().string();
  } else {
    build_procedural(o, w);
  }
  if (!o.changes.empty()) mode += "/changes:" + o.changes;
  SimResult result;
  result.log_id = make_log_id(o.seed, mode);
  const std::string& id = result.log_id;
  result.log_dir = o.out_root / id;
  result.truth_dir = o.out_root / (id + ".truth");
  TBV_CHECK(!fs::exists(result.log_dir), result.log_dir.string(),
            "already exists (remove it or use another seed)");
  spdlog::info("simulating {} ({}), {:.2f} s", id, mode, w.duration_s);

  TextureParams tp = o.texture;
  tp.seed = seed_for(o.seed, "texture");
  const SensorSchedule sched = make_schedule(w.start_ns, w.duration_s, w.rig, o.camera_rate_hz,
                                             o.lidar_rate_hz, seed_for(o.seed, "schedule"));
  TBV_CHECK(!sched.lidar.empty(), "--duration", "too short for a single LiDAR sweep");
  PaintSet paint = paint_from_map(w.map, tp);
  const AppliedChanges applied = apply_changes(changes, w, sched, tp, paint);
  std::vector<Polyline2> rings;
  for (const auto& d : w.map.drivable_areas) rings.push_back(to_xy(d.boundary));
  const WorldTexture texture(tp, rings, std::move(paint));

  // Map folder.
  const fs::path map_dir = result.log_dir / "map";
  write_file_atomic(map_dir / fmt::format("log_map_archive_{}____{}_city_00000.json", id, w.city),
                    w.map.to_json_text());
  const fs::path npy_path = map_dir / fmt::format("{}_ground_height_surface____{}.npy", id, w.city);
  const fs::path sim2_path = map_dir / fmt::format("{}___img_Sim2_city.json", id);
  HeightGrid grid;
  if (w.analytic) {
    const RasterOut raster = procedural_raster(w, texture, o.raster_margin_m);
    npy::write_file(raster.array, npy::DType::Float16, npy_path);
    write_file_atomic(sim2_path, sim2_json(raster.x0, raster.y0));
    double xmin = 1e300, ymin = 1e300, xmax = -1e300, ymax = -1e300;
    for (auto ts : sched.all) {
      const Eigen::Vector3d p = w.trajectory->pose_at(ts).translation();
      xmin = std::min(xmin, p.x());
      ymin = std::min(ymin, p.y());
      xmax = std::max(xmax, p.x());
      ymax = std::max(ymax, p.y());
    }
    const double r = o.scene_radius_m;
    grid = sample_analytic(*w.analytic, raster.x0, raster.y0, xmin - r, ymin - r, xmax + r, ymax + r);
  } else {
    const fs::path src_map = w.source_log / "map";
    write_file_atomic(npy_path, read_file(find_one(src_map, "", ".npy")));
    write_file_atomic(sim2_path, read_file(find_one(src_map, "", "___img_Sim2_city.json")));
    grid = grid_from_raster(*w.real_raster);
  }
  const SimScene scene(grid, w.boxes);
  spdlog::info("true ground: {} x {} vertices at {} m, {} triangles, {} boxes", grid.cols, grid.rows,
               grid.res, scene.ground_triangles(), w.boxes.size());

  // Poses and calibration.
  write_table(pose_table(w, sched), result.log_dir / "city_SE3_egovehicle.feather");
  write_table(intrinsics_table(w.rig), result.log_dir / "calibration" / "intrinsics.feather");
  write_table(extrinsics_table(w.rig), result.log_dir / "calibration" / "egovehicle_SE3_sensor.feather");

  // Cameras: every (camera, timestamp) job is independent; pixels are parallel inside.
  if (o.write_cameras) render_cameras(o, w, sched, scene, texture, result);
  if (o.write_lidar) {
    tbb::parallel_for(std::size_t{0}, sched.lidar.size(), [&](std::size_t k) {
      const auto ts = sched.lidar[k];
      const auto pts =
          simulate_sweep(scene, texture, w.rig, w.trajectory->pose_at(ts), o.lidar,
                         hash_combine(stable_hash64(id + "/lidar"), static_cast<std::uint64_t>(ts)));
      write_table(sweep_table(pts), result.log_dir / "sensors" / "lidar" / fmt::format("{}.feather", ts));
    });
    result.lidar_sweeps = sched.lidar.size();
  }
  result.slipped_rays_recast = scene.slipped_rays_recast();

  // Truth folder.
  json truth;
  truth["format"] = "tbvgen-sim-truth";
  truth["format_version"] = 1;
  truth["log_id"] = id;
  truth["mode"] = w.analytic ? "procedural" : "from_log";
  truth["mode_key"] = mode;
  truth["seed"] = std::to_string(o.seed);
  truth["city"] = w.city;
  truth["duration_s"] = w.duration_s;
  truth["start_timestamp_ns"] = w.start_ns;
  if (w.analytic)
    truth["ground"] = w.analytic->params();
  else
    truth["ground"] = {{"type", "raster"},
                       {"file", (fs::path("..") / id / "map" / npy_path.filename()).string()},
                       {"sim2_file", (fs::path("..") / id / "map" / sim2_path.filename()).string()}};
  truth["ground_mesh"] = {{"x0_m", grid.x0},
                          {"y0_m", grid.y0},
                          {"res_m", grid.res},
                          {"rows", grid.rows},
                          {"cols", grid.cols},
                          {"triangles", scene.ground_triangles()},
                          {"vertex",
                           "(r, c) at (x0 + (c + 0.5) res, y0 + (r + 0.5) res); quad (r,c)-(r,c+1)-(r+1,c+1) "
                           "+ (r,c)-(r+1,c+1)-(r+1,c)"}};
  truth["world_texture"] = texture.to_json();
  truth["boxes"] = json::array();
  for (const auto& b : w.boxes)
    truth["boxes"].push_back({{"label", b.label},
                              {"min", {b.min_corner.x(), b.min_corner.y(), b.min_corner.z()}},
                              {"max", {b.max_corner.x(), b.max_corner.y(), b.max_corner.z()}},
                              {"color", {b.color.x(), b.color.y(), b.color.z()}}});
  truth["changes"] = applied.events;
  truth["cameras"] = json::array();
  for (const auto& c : w.rig.cameras) truth["cameras"].push_back(camera_to_json(c));
  truth["lidar"] = {{"azimuth_step_deg", o.lidar.azimuth_step_deg},
                    {"max_range_m", o.lidar.max_range_m},
                    {"min_range_m", o.lidar.min_range_m},
                    {"units", json::array()}};
  for (const auto& l : w.rig.lidars)
    truth["lidar"]["units"].push_back({{"name", l.name},
                                       {"egovehicle_SE3_lidar", pose_to_json(l.ego_SE3_lidar)},
                                       {"elevations_deg", l.elevations_deg},
                                       {"first_laser_number", l.first_laser_number}});
  if (w.route)
    truth["route"] = {{"lane_ids", w.route->lane_ids},
                      {"movement", w.route->movement},
                      {"from_arm", w.town.arms[static_cast<std::size_t>(w.route->from_arm)].name},
                      {"to_arm", w.town.arms[static_cast<std::size_t>(w.route->to_arm)].name}};
  truth["timestamps"] = {{"lidar", sched.lidar}, {"cameras", sched.cameras}};
  write_orthophoto(o, w, sched, texture, result.truth_dir, truth);
  write_file_atomic(result.truth_dir / "truth.json", truth.dump(1));
  const json annotations = json::array({{{"log_id", id},
                                         {"_comment", "simulated world edits (tbv-simulate --changes)"},
                                         {"events", applied.events}}});
  write_file_atomic(result.truth_dir / "annotations.json", annotations.dump(1));
  return result;
}

}  // namespace tbv::sim
