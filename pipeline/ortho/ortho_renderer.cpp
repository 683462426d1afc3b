#include "ortho/ortho_renderer.h"

#include <embree3/rtcore.h>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/enumerable_thread_specific.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include "core/config.h"
#include "core/error.h"
#include "ortho/hole_fill.h"
#include "ortho/inverse_projection.h"

namespace tbv {
namespace {

constexpr int kTilePx = 32;     // cast work unit (pixels per side)
constexpr int kPacketSide = 4;  // 4x4 = 16-ray packets
constexpr int kAggregateBandRows = 8;

double elapsed_ms(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

BevCanvasSpec snapped(BevCanvasSpec spec) {
  // The orthoimage always uses the snapped lattice (as the reference's sensor crop does); the
  // reference's truncated window is a map-raster comparison option only.
  spec.centre_rule = CentreRule::Snapped;
  return spec;
}

/// A hit before per-image de-duplication.
struct RawHit {
  std::int32_t gcol = 0, grow = 0;
  std::uint16_t footprint_q = 0;
  std::array<std::uint8_t, 3> rgb{};
};

struct TileResult {
  std::vector<RawHit> hits;
  CastStats stats;
};

void add_stats(CastStats& into, const CastStats& s) {
  into.rays += s.rays;
  into.masked += s.masked;
  into.hits += s.hits;
  into.back_face += s.back_face;
  into.not_ground += s.not_ground;
  into.cells += s.cells;
}

/// lattice_cell() for one canvas with its loop invariants (the rounded centre index) hoisted:
/// the same double operations as BevCanvas::city_to_pixel and BevCanvas::pixel_index, inline.
struct LatticeMapper {
  explicit LatticeMapper(const BevCanvas& canvas)
      : resolution(canvas.resolution()),
        centre(canvas.centre_index()),
        half_px(canvas.half_extent_px()),
        cx(static_cast<int>(std::lround(canvas.centre_index().x()))),
        cy(static_cast<int>(std::lround(canvas.centre_index().y()))) {}
  Eigen::Vector2i cell(const Eigen::Vector3d& city) const {
    const double col = (city.x() / resolution - centre.x()) + half_px;
    const double row = half_px - (city.y() / resolution - centre.y());
    return {static_cast<int>(std::floor(col + 0.5)) - half_px + cx,
            static_cast<int>(std::floor(row + 0.5)) - half_px - cy};
  }
  double resolution;
  Eigen::Vector2d centre;
  int half_px, cx, cy;
};

/// Everything a cast task needs about the image, precomputed once.
struct CastSetup {
  const EmbreeScene* scene = nullptr;
  const CameraImage* image = nullptr;
  const GroundRaster* raster = nullptr;
  const OrthoOptions* options = nullptr;
  const LatticeMapper* lattice = nullptr;
  Eigen::Matrix3f city_R_cam;
  Eigen::Vector3f origin_local;
  float focal = 1.0f;
  double cx = 0, cy = 0, inv_fx = 1, inv_fy = 1;
  // The local mesh's height range, widened by 1 cm for rounding: a ray can only hit where it runs
  // inside this slab (nothing in range lies above or below it), so each ray's interval is clipped
  // to it. Exact: a hit's t does not depend on the interval, only whether it lies inside.
  HeightRange ground_slab;
  // Sky culling of whole packets: the un-normalised ray direction's z is the affine function
  // sky_a * col + sky_b * row + sky_c of the pixel (its camera-frame z is 1); a ray whose unit
  // direction has z > sky_limit cannot descend to the slab top within the casting range.
  double sky_a = 0, sky_b = 0, sky_c = 0;
  double sky_limit = std::numeric_limits<double>::infinity();
};

/// True when no ray of the 4x4 packet at (col0, row0) can reach the ground slab. A unit
/// direction's z is at least the un-normalised one's when that is negative (the norm is >= 1),
/// and an affine function is smallest at a corner, so the corner test is conservative.
bool packet_sees_only_sky(const CastSetup& s, int col0, int row0) {
  constexpr double kMargin = 1e-4;
  const double col = s.sky_a > 0 ? col0 : col0 + kPacketSide - 1;
  const double row = s.sky_b > 0 ? row0 : row0 + kPacketSide - 1;
  return s.sky_a * col + s.sky_b * row + s.sky_c > s.sky_limit + kMargin;
}

/// Counts a skipped packet's rays as cast-and-missed, so the statistics do not depend on it.
void count_skipped_packet(const CastSetup& s, int col0, int row0, TileResult& out) {
  const cv::Mat& mask = s.image->mask;
  for (int row = row0; row < std::min(row0 + kPacketSide, s.image->rgb.rows); ++row)
    for (int col = col0; col < std::min(col0 + kPacketSide, s.image->rgb.cols); ++col) {
      if (!mask.empty() && mask.ptr<std::uint8_t>(row)[col] != 0)
        ++out.stats.masked;
      else
        ++out.stats.rays;
    }
}

/// The part of (tnear, tfar] where a ray from the camera along the unit `dir` runs inside
/// s.ground_slab; false when there is none (the sky, and rays that stay above the ground within
/// the casting range).
bool clip_to_ground_slab(const CastSetup& s, const Eigen::Vector3f& dir, float& tnear, float& tfar) {
  const float oz = s.origin_local.z();
  if (dir.z() == 0.0f) return oz >= s.ground_slab.lowest && oz <= s.ground_slab.highest;
  const float inverse_dz = 1.0f / dir.z();
  const float to_high = (s.ground_slab.highest - oz) * inverse_dz;
  const float to_low = (s.ground_slab.lowest - oz) * inverse_dz;
  tnear = std::max(tnear, std::min(to_high, to_low));
  tfar = std::min(tfar, std::max(to_high, to_low));
  return tnear <= tfar;
}

void cast_packet(const CastSetup& s, int col0, int row0, TileResult& out) {
  if (packet_sees_only_sky(s, col0, row0)) {
    count_skipped_packet(s, col0, row0, out);
    return;
  }
  const cv::Mat& rgb = s.image->rgb;
  const cv::Mat& mask = s.image->mask;
  const bool has_mask = !mask.empty();
  alignas(64) int valid[16];
  alignas(64) RTCRayHit16 rh;
  // The 16 directions and intervals first, in a loop with no data-dependent branch, so that the
  // square roots and divisions of different rays overlap instead of waiting on each other.
  Eigen::Vector3f dirs[16];
  float tnear[16], tfar[16];
  bool reaches_ground[16];
  for (int k = 0; k < 16; ++k) {
    const int col = col0 + k % kPacketSide, row = row0 + k / kPacketSide;
    // PinholeCamera::pixel_ray's formula (ray through the centre of pixel (col, row), real
    // principal point), inlined in float for speed.
    const Eigen::Vector3f d_cam(static_cast<float>((col - s.cx) * s.inv_fx),
                                static_cast<float>((row - s.cy) * s.inv_fy), 1.0f);
    dirs[k] = (s.city_R_cam * d_cam).normalized();
    tnear[k] = static_cast<float>(s.options->min_range_m);
    tfar[k] = static_cast<float>(s.options->max_range_m);
    reaches_ground[k] = clip_to_ground_slab(s, dirs[k], tnear[k], tfar[k]);
  }
  bool any = false;
  for (int k = 0; k < 16; ++k) {
    const int col = col0 + k % kPacketSide, row = row0 + k / kPacketSide;
    valid[k] = 0;
    rh.ray.tnear[k] = 0.0f;
    rh.ray.tfar[k] = -1.0f;
    rh.ray.org_x[k] = rh.ray.org_y[k] = rh.ray.org_z[k] = 0.0f;
    rh.ray.dir_x[k] = rh.ray.dir_y[k] = 0.0f;
    rh.ray.dir_z[k] = 1.0f;
    rh.ray.mask[k] = 0xFFFFFFFFu;
    rh.ray.flags[k] = 0;
    rh.ray.time[k] = 0.0f;
    rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    if (col >= rgb.cols || row >= rgb.rows) continue;
    if (has_mask && mask.ptr<std::uint8_t>(row)[col] != 0) {
      ++out.stats.masked;
      continue;
    }
    ++out.stats.rays;
    if (!reaches_ground[k]) continue;
    valid[k] = -1;
    any = true;
    rh.ray.org_x[k] = s.origin_local.x();
    rh.ray.org_y[k] = s.origin_local.y();
    rh.ray.org_z[k] = s.origin_local.z();
    rh.ray.dir_x[k] = dirs[k].x();
    rh.ray.dir_y[k] = dirs[k].y();
    rh.ray.dir_z[k] = dirs[k].z();
    rh.ray.tnear[k] = tnear[k];
    rh.ray.tfar[k] = tfar[k];
  }
  if (!any) return;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  rtcIntersect16(valid, s.scene->handle(), &context, &rh);
  for (int k = 0; k < 16; ++k) {
    if (valid[k] == 0 || rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) continue;
    const std::uint32_t prim = rh.hit.primID[k];
    const float t = rh.ray.tfar[k];
    if (!s.scene->front_facing(prim, dirs[k])) {
      ++out.stats.back_face;
      continue;
    }
    const Eigen::Vector3d city = s.scene->to_city(s.origin_local + t * dirs[k]);
    if (s.raster != nullptr && s.options->ground_filter &&
        !s.raster->is_ground(city, s.options->ground_filter_threshold_m)) {
      ++out.stats.not_ground;
      continue;
    }
    ++out.stats.hits;
    const double cos_incidence = std::abs(s.scene->normal(prim).dot(dirs[k]));
    // Filled in place: a RawHit assembled on the stack and copied in stalled on the copy's
    // 16-byte load of the fields just stored (store forwarding).
    RawHit& hit = out.hits.emplace_back();
    const Eigen::Vector2i cell = s.lattice->cell(city);
    hit.gcol = cell.x();
    hit.grow = cell.y();
    hit.footprint_q = quantise_footprint(pixel_footprint_m(t, cos_incidence, s.focal));
    const int col = col0 + k % kPacketSide, row = row0 + k / kPacketSide;
    const cv::Vec3b& c = rgb.at<cv::Vec3b>(row, col);
    hit.rgb = {c[0], c[1], c[2]};
  }
}

/// The best hit of each cell among by_row[begin, end) (one lattice row), appended to `row` in
/// column order. `best` is all null on entry and on return.
void reduce_row(const std::vector<const RawHit*>& by_row, std::uint32_t begin, std::uint32_t end,
                std::int32_t cmin, std::vector<const RawHit*>& best, std::vector<HitSample>& row) {
  if (begin == end) return;
  std::int32_t lo = std::numeric_limits<std::int32_t>::max(), hi = std::numeric_limits<std::int32_t>::min();
  for (std::uint32_t i = begin; i < end; ++i) {
    const RawHit* h = by_row[i];
    const RawHit*& slot = best[static_cast<std::size_t>(h->gcol - cmin)];
    if (slot == nullptr || h->footprint_q < slot->footprint_q) slot = h;
    lo = std::min(lo, h->gcol);
    hi = std::max(hi, h->gcol);
  }
  for (std::int32_t c = lo; c <= hi; ++c) {
    const RawHit*& slot = best[static_cast<std::size_t>(c - cmin)];
    if (slot == nullptr) continue;
    row.push_back({slot->gcol, slot->footprint_q, slot->rgb});
    slot = nullptr;
  }
}

/// One sample per cell (the smallest footprint; on a tie the first in tile/pixel order), sorted
/// by (grow, gcol). Hits are bucketed by lattice row (stable counting sort), then each row is
/// reduced on its own, rows in parallel, into a per-row slice of the output.
void deduplicate(const std::vector<TileResult>& tiles, ImageHits& out) {
  std::int32_t rmin = std::numeric_limits<std::int32_t>::max(),
               rmax = std::numeric_limits<std::int32_t>::min();
  std::int32_t cmin = rmin, cmax = rmax;
  std::size_t total = 0;
  for (const TileResult& t : tiles)
    for (const RawHit& h : t.hits) {
      rmin = std::min(rmin, h.grow);
      rmax = std::max(rmax, h.grow);
      cmin = std::min(cmin, h.gcol);
      cmax = std::max(cmax, h.gcol);
      ++total;
    }
  if (total == 0) {
    out.rows = {0};
    return;
  }
  const auto height = static_cast<std::size_t>(rmax - rmin) + 1;
  const auto width = static_cast<std::size_t>(cmax - cmin) + 1;
  std::vector<std::uint32_t> start(height + 1, 0);
  for (const TileResult& t : tiles)
    for (const RawHit& h : t.hits) ++start[static_cast<std::size_t>(h.grow - rmin) + 1];
  for (std::size_t r = 0; r < height; ++r) start[r + 1] += start[r];
  std::vector<const RawHit*> by_row(total);
  {
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (const TileResult& t : tiles)
      for (const RawHit& h : t.hits) by_row[fill[static_cast<std::size_t>(h.grow - rmin)]++] = &h;
  }
  // Per row: the best hit of each cell, then the cells in column order. The per-cell scratch
  // is one array per worker thread, reset cell by cell as the row is emitted (allocating and
  // zeroing it per row cost more than the reduction itself).
  std::vector<std::vector<HitSample>> rows(height);
  oneapi::tbb::enumerable_thread_specific<std::vector<const RawHit*>> scratch(
      [width] { return std::vector<const RawHit*>(width, nullptr); });
  oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, height),
                            [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
                              std::vector<const RawHit*>& best = scratch.local();
                              for (std::size_t r = range.begin(); r != range.end(); ++r)
                                reduce_row(by_row, start[r], start[r + 1], cmin, best, rows[r]);
                            });
  out.grow0 = rmin;
  out.rows.assign(height + 1, 0);
  std::size_t cells = 0;
  for (const auto& row : rows) cells += row.size();
  out.samples.reserve(cells);
  for (std::size_t r = 0; r < height; ++r) {
    out.rows[r] = static_cast<std::uint32_t>(out.samples.size());
    out.samples.insert(out.samples.end(), rows[r].begin(), rows[r].end());
  }
  out.rows[height] = static_cast<std::uint32_t>(out.samples.size());
}

}  // namespace

OrthoMode parse_ortho_mode(const std::string& name, const std::string& where) {
  if (name == "raycast") return OrthoMode::raycast;
  if (name == "inverse") return OrthoMode::inverse;
  fail(where, "key 'ortho.mode' must be raycast or inverse (got '{}')", name);
}

std::string to_string(OrthoMode mode) {
  return mode == OrthoMode::raycast ? "raycast" : "inverse";
}

GapFill parse_gap_fill(const std::string& name, const std::string& where) {
  if (name == "closing") return GapFill::closing;
  if (name == "linear_triangulation") return GapFill::linear_triangulation;
  fail(where, "key 'ortho.fill' must be closing or linear_triangulation (got '{}')", name);
}

std::string to_string(GapFill fill) {
  return fill == GapFill::closing ? "closing" : "linear_triangulation";
}

namespace {

/// ortho.max_range_m: crop | none | metres (see OrthoOptions::max_range_m).
double range_limit(const Config& config) {
  const nlohmann::json& value = config.option_value("ortho.max_range_m");  // checked: a word or > 0
  if (value == "crop") return std::sqrt(2.0) * config.option<double>("bev.half_extent_m") + kCropRangeMarginM;
  if (value == "none") return std::numeric_limits<double>::infinity();
  return value.get<double>();
}

}  // namespace

OrthoOptions OrthoOptions::from_config(const Config& config) {
  OrthoOptions o;
  const std::string& where = config.origin();
  o.mode = parse_ortho_mode(config.option<std::string>("ortho.mode"), where);
  o.ring_buffer_per_camera = config.option<int>("ortho.ring_buffer_per_camera");
  o.max_range_m = range_limit(config);
  o.fill = parse_gap_fill(config.option<std::string>("ortho.fill"), where);
  o.min_range_m = config.option<double>("ortho.min_range_m");
  o.ground_filter_threshold_m = config.option<double>("ortho.ground_filter_threshold_m");
  o.ground_filter = config.option<bool>("ortho.ground_filter");
  o.hole_fill_max_px = config.option<int>("ortho.hole_fill_max_px");
  o.output_format = config.option<std::string>("ortho.output_format");
  o.jpeg_quality = config.option<int>("ortho.jpeg_quality");
  o.decode_scale = config.option<int>("ortho.decode_scale");
  o.mask_dir = config.option<std::string>("ortho.mask_dir");
  o.occlusion_epsilon_m = config.option<double>("ortho.occlusion_epsilon_m");
  TBV_CHECK(std::isfinite(o.min_range_m) && o.min_range_m > 0 && o.min_range_m < o.max_range_m, where,
            "key 'ortho.min_range_m' must be in (0, max_range_m)");
  TBV_CHECK(o.decode_scale == 0 || o.decode_scale == 1 || o.decode_scale == 2 || o.decode_scale == 4 ||
                o.decode_scale == 8,
            where, "key 'ortho.decode_scale' must be 0 (auto), 1, 2, 4 or 8");
  return o;
}

int decode_scale_for(const PinholeCamera& full_camera, const OrthoOptions& options, double bev_resolution_m) {
  if (options.decode_scale != 0) return options.decode_scale;
  const double f = std::min(full_camera.fx(), full_camera.fy());
  for (int s : {8, 4, 2})
    if (s * options.max_range_m / f <= bev_resolution_m) return s;
  return 1;
}

ObservationKey observation_key(std::uint16_t footprint_q, std::uint32_t sequence, int camera_index) {
  return (static_cast<ObservationKey>(footprint_q) << 40) |
         (static_cast<ObservationKey>(0xFFFFFFFFu - sequence) << 8) |
         static_cast<ObservationKey>(static_cast<std::uint8_t>(camera_index));
}

Eigen::Vector2i lattice_cell(const BevCanvas& canvas, const Eigen::Vector2d& city_xy) {
  const cv::Point p = BevCanvas::pixel_index(canvas.city_to_pixel(city_xy));
  const int h = canvas.half_extent_px();
  const auto cx = static_cast<int>(std::lround(canvas.centre_index().x()));
  const auto cy = static_cast<int>(std::lround(canvas.centre_index().y()));
  return {p.x - h + cx, p.y - h - cy};
}

Eigen::Vector2i lattice_to_pixel(const BevCanvas& canvas, std::int32_t gcol, std::int32_t grow) {
  const int h = canvas.half_extent_px();
  const auto cx = static_cast<int>(std::lround(canvas.centre_index().x()));
  const auto cy = static_cast<int>(std::lround(canvas.centre_index().y()));
  return {gcol + h - cx, grow + h + cy};
}

ImageHits cast_image(const EmbreeScene& scene, const CameraImage& image, const GroundRaster* raster,
                     const OrthoOptions& options, const BevCanvasSpec& spec, CastStats* stats) {
  const PinholeCamera& camera = image.camera;
  TBV_CHECK(
      image.rgb.type() == CV_8UC3 && image.rgb.cols == camera.width() && image.rgb.rows == camera.height(),
      camera.name(), "image is {}x{} (type {}), camera is {}x{}", image.rgb.cols, image.rgb.rows,
      image.rgb.type(), camera.width(), camera.height());
  TBV_CHECK(image.mask.empty() || (image.mask.type() == CV_8U && image.mask.size() == image.rgb.size()),
            camera.name(), "the ego mask does not match the image");
  const SE3 city_SE3_cam = image.city_SE3_camera();
  const BevCanvas canvas(city_SE3_cam.translation().head<2>(), snapped(spec));
  const LatticeMapper lattice(canvas);
  CastSetup setup;
  setup.scene = &scene;
  setup.image = &image;
  setup.raster = raster;
  setup.options = &options;
  setup.lattice = &lattice;
  setup.city_R_cam = city_SE3_cam.rotation().cast<float>();
  setup.origin_local = scene.to_local(city_SE3_cam.translation());
  setup.focal = static_cast<float>(std::sqrt(camera.fx() * camera.fy()));
  setup.cx = camera.cx();
  setup.cy = camera.cy();
  setup.inv_fx = 1.0 / camera.fx();
  setup.inv_fy = 1.0 / camera.fy();
  constexpr float kRoundingMarginM = 0.01f;
  setup.ground_slab = scene.height_range_within(setup.origin_local, static_cast<float>(options.max_range_m));
  setup.ground_slab.lowest -= kRoundingMarginM;
  setup.ground_slab.highest += kRoundingMarginM;
  const Eigen::Matrix3d R = city_SE3_cam.rotation();
  setup.sky_a = R(2, 0) / camera.fx();
  setup.sky_b = R(2, 1) / camera.fy();
  setup.sky_c = R(2, 2) - R(2, 0) * camera.cx() / camera.fx() - R(2, 1) * camera.cy() / camera.fy();
  const double height_above_slab = setup.origin_local.z() - setup.ground_slab.highest;
  if (height_above_slab > 0.0) setup.sky_limit = -height_above_slab / options.max_range_m;

  const int tiles_x = (camera.width() + kTilePx - 1) / kTilePx;
  const int tiles_y = (camera.height() + kTilePx - 1) / kTilePx;
  std::vector<TileResult> tiles(static_cast<std::size_t>(tiles_x) * static_cast<std::size_t>(tiles_y));
  oneapi::tbb::parallel_for(std::size_t{0}, tiles.size(), [&](std::size_t t) {
    const int col0 = static_cast<int>(t % static_cast<std::size_t>(tiles_x)) * kTilePx;
    const int row0 = static_cast<int>(t / static_cast<std::size_t>(tiles_x)) * kTilePx;
    tiles[t].hits.reserve(kTilePx * kTilePx);
    for (int r = row0; r < std::min(row0 + kTilePx, camera.height()); r += kPacketSide)
      for (int c = col0; c < std::min(col0 + kTilePx, camera.width()); c += kPacketSide)
        cast_packet(setup, c, r, tiles[t]);
  });
  ImageHits out;
  out.camera_index = image.camera_index;
  out.sequence = image.sequence;
  deduplicate(tiles, out);
  if (stats != nullptr) {
    for (const TileResult& t : tiles) add_stats(*stats, t.stats);
    stats->cells += out.samples.size();
  }
  return out;
}

OrthoImageRenderer::OrthoImageRenderer(const TriangleMesh& city_mesh, const OrthoOptions& options,
                                       const BevCanvasSpec& spec, const GroundRaster* raster)
    : options_(options), spec_(snapped(spec)), raster_(raster), mesh_(city_mesh), scene_(mesh_) {
  if (options_.mode == OrthoMode::inverse)
    inverse_ = std::make_unique<InverseProjector>(mesh_, scene_, options_,
                                                  options_.ground_filter ? raster_ : nullptr);
}

OrthoImageRenderer::~OrthoImageRenderer() = default;

void OrthoImageRenderer::add_image(CameraImage image) {
  const auto capacity = static_cast<std::size_t>(options_.ring_buffer_per_camera);
  if (options_.mode == OrthoMode::raycast) {
    const auto start = std::chrono::steady_clock::now();
    ImageHits hits = cast_image(scene_, image, raster_, options_, spec_, &cast_stats_);
    times_.cast_ms += elapsed_ms(start);
    hits_.try_emplace(image.camera_index, capacity).first->second.push(std::move(hits));
    return;
  }
  const int camera_index = image.camera_index;
  images_.try_emplace(camera_index, capacity)
      .first->second.push(std::make_shared<const CameraImage>(std::move(image)));
}

std::size_t OrthoImageRenderer::buffered_images() const {
  std::size_t n = 0;
  for (const auto& [camera, buffer] : hits_) n += buffer.size();
  for (const auto& [camera, buffer] : images_) n += buffer.size();
  return n;
}

std::size_t OrthoImageRenderer::buffered_bytes() const {
  std::size_t n = 0;
  for (const auto& [camera, buffer] : hits_)
    for (const ImageHits& h : buffer) n += h.bytes();
  for (const auto& [camera, buffer] : images_)
    for (const auto& image : buffer) n += image->rgb.total() * image->rgb.elemSize();
  return n;
}

OrthoImage OrthoImageRenderer::aggregate_hits(const BevCanvas& canvas) const {
  const int n = canvas.size_px();
  std::vector<const ImageHits*> lists;
  for (const auto& [camera, buffer] : hits_)
    for (const ImageHits& h : buffer) lists.push_back(&h);
  OrthoImage out;
  out.rgb = cv::Mat(n, n, CV_8UC3, cv::Scalar(0, 0, 0));
  out.valid = cv::Mat(n, n, CV_8U, cv::Scalar(kValidNever));
  const int bands = (n + kAggregateBandRows - 1) / kAggregateBandRows;
  // The keys of one band at a time (8 rows, 128 KB at 2001 px), per worker thread: a whole-canvas
  // key array (32 MB) cost more to clear and to stream through than the comparisons themselves.
  oneapi::tbb::enumerable_thread_specific<std::vector<ObservationKey>> band_keys(
      [n] { return std::vector<ObservationKey>(static_cast<std::size_t>(kAggregateBandRows) * n); });
  // Global lattice (0, 0) in this canvas: col = gcol + origin.x, row = grow + origin.y.
  const Eigen::Vector2i origin = lattice_to_pixel(canvas, 0, 0);
  oneapi::tbb::parallel_for(0, bands, [&](int band) {
    std::vector<ObservationKey>& keys = band_keys.local();
    std::fill(keys.begin(), keys.end(), kNoObservation);
    for (int row = band * kAggregateBandRows; row < std::min(n, (band + 1) * kAggregateBandRows); ++row) {
      ObservationKey* row_keys = keys.data() + static_cast<std::size_t>(row - band * kAggregateBandRows) *
                                                   static_cast<std::size_t>(n);
      auto* row_rgb = out.rgb.ptr<cv::Vec3b>(row);
      for (const ImageHits* h : lists) {
        const std::int64_t k = static_cast<std::int64_t>(row - origin.y()) - h->grow0;
        if (k < 0 || k + 1 >= static_cast<std::int64_t>(h->rows.size())) continue;
        const ObservationKey image_key = observation_key(0, h->sequence, h->camera_index);
        for (std::uint32_t s = h->rows[static_cast<std::size_t>(k)];
             s < h->rows[static_cast<std::size_t>(k) + 1]; ++s) {
          const HitSample& sample = h->samples[s];
          const int col = sample.gcol + origin.x();
          if (col < 0 || col >= n) continue;
          const ObservationKey key = image_key | (static_cast<ObservationKey>(sample.footprint_q) << 40);
          if (key < row_keys[col]) {
            row_keys[col] = key;
            row_rgb[col] = cv::Vec3b(sample.rgb[0], sample.rgb[1], sample.rgb[2]);
          }
        }
      }
      auto* valid = out.valid.ptr<std::uint8_t>(row);
      for (int col = 0; col < n; ++col)
        if (row_keys[col] != kNoObservation) valid[col] = kValidObserved;
    }
  });
  return out;
}

OrthoImage OrthoImageRenderer::render(const Eigen::Vector2d& ego_xy) {
  const BevCanvas canvas(ego_xy, spec_);
  auto start = std::chrono::steady_clock::now();
  OrthoImage out;
  if (options_.mode == OrthoMode::raycast) {
    out = aggregate_hits(canvas);
  } else {
    std::vector<const CameraImage*> images;
    for (const auto& [camera, buffer] : images_)
      for (const auto& image : buffer) images.push_back(image.get());
    inverse_->render(canvas, images, out.rgb, out.valid);
  }
  out.observed = static_cast<std::size_t>(cv::countNonZero(out.valid));
  times_.aggregate_ms += elapsed_ms(start);
  start = std::chrono::steady_clock::now();
  out.filled = options_.fill == GapFill::linear_triangulation
                   ? fill_linear_triangulation(out.rgb, out.valid)
                   : fill_holes(out.rgb, out.valid, options_.hole_fill_max_px);
  times_.fill_ms += elapsed_ms(start);
  return out;
}

}  // namespace tbv
