#include "ortho/ortho_renderer.h"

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
#include "ortho/mesh_view.h"

namespace tbv {
namespace {

constexpr int kCastBandRows = 16;  // cast work unit: image rows rasterised together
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

/// lattice_cell() for one canvas with its loop invariants (the rounded centre index) hoisted and
/// the division by the resolution made a multiplication (the divider is the bottleneck of the
/// per-hit arithmetic): it can differ from BevCanvas::city_to_pixel only for a point within an
/// ulp or two of a cell border.
struct LatticeMapper {
  explicit LatticeMapper(const BevCanvas& canvas)
      : inverse_resolution(1.0 / canvas.resolution()),
        centre(canvas.centre_index()),
        half_px(canvas.half_extent_px()),
        cx(static_cast<int>(std::lround(canvas.centre_index().x()))),
        cy(static_cast<int>(std::lround(canvas.centre_index().y()))) {}
  Eigen::Vector2i cell(const Eigen::Vector3d& city) const {
    const double col = (city.x() * inverse_resolution - centre.x()) + half_px;
    const double row = half_px - (city.y() * inverse_resolution - centre.y());
    return {static_cast<int>(std::floor(col + 0.5)) - half_px + cx,
            static_cast<int>(std::floor(row + 0.5)) - half_px - cy};
  }
  double inverse_resolution;
  Eigen::Vector2d centre;
  int half_px, cx, cy;
};

/// Everything a cast task needs about the image, precomputed once.
struct CastSetup {
  const MeshView* view = nullptr;
  const CameraImage* image = nullptr;
  const GroundRaster* raster = nullptr;
  const OrthoOptions* options = nullptr;
  const LatticeMapper* lattice = nullptr;
  Eigen::Matrix3d city_R_cam;
  Eigen::Vector3d centre;  // camera centre, city frame
  double focal = 1.0;
};

/// The hits of image rows [row0, row1): each unmasked pixel's nearest surface, kept when it is
/// within range, front-facing and ground, in row-major pixel order.
/// Per worker thread: the depth buffer of one band and the hits of one row before merging.
struct CastScratch {
  std::vector<PixelSurface> surfaces;
  std::vector<RawHit> row_hits;
};

/// The hits of one image row, in column order, into scratch.row_hits (returns how many).
std::size_t cast_row(const CastSetup& s, int row, const PixelSurface* surface, CastScratch& scratch,
                     CastStats& counts) {
  const MeshView& view = *s.view;
  const std::uint8_t* masked = s.image->mask.empty() ? nullptr : s.image->mask.ptr<std::uint8_t>(row);
  const auto* colours = s.image->rgb.ptr<cv::Vec3b>(row);
  const std::vector<ViewTriangle>& triangles = view.triangles();
  const double steps_per_focal = 1.0 / (kFootprintStepM * s.focal);
  const double max_range = s.options->max_range_m;
  const GroundRaster* raster = s.options->ground_filter ? s.raster : nullptr;
  const double threshold = s.options->ground_filter_threshold_m;
  const double y = view.y(row);
  RawHit* out = scratch.row_hits.data();
  std::size_t n = 0;
  for (int col = 0; col < view.width(); ++col) {
    if (masked != nullptr && masked[col] != 0) {
      ++counts.masked;
      continue;
    }
    ++counts.rays;
    const PixelSurface& hit = surface[col];
    if (hit.triangle < 0) continue;
    const double x = view.x(col);
    const double length = std::sqrt(x * x + y * y + 1.0);  // of the ray (x, y, 1)
    if (hit.t * length > max_range) continue;
    const ViewTriangle& tri = triangles[static_cast<std::size_t>(hit.triangle)];
    const double normal_dot_ray = edge_value(tri.normal, x, y);
    if (!(normal_dot_ray < 0.0)) {  // the nearest surface turns its back: the camera is under it
      ++counts.back_face;
      continue;
    }
    const Eigen::Vector3d city = s.centre + s.city_R_cam * Eigen::Vector3d(hit.t * x, hit.t * y, hit.t);
    if (raster != nullptr && !raster->is_ground(city, threshold)) {
      ++counts.not_ground;
      continue;
    }
    ++counts.hits;
    // pixel_footprint_m(t, cos) in steps, with t = hit.t * length and
    // cos = -normal_dot_ray / (|normal| * length): one square root and one division.
    const double cos_times_length =
        std::max(-normal_dot_ray * tri.inverse_normal_norm, kMinCosIncidence * length);
    RawHit& raw = out[n++];
    raw.footprint_q =
        quantise_footprint_steps(steps_per_focal * hit.t * length * std::sqrt(length / cos_times_length));
    const Eigen::Vector2i cell = s.lattice->cell(city);
    raw.gcol = cell.x();
    raw.grow = cell.y();
    raw.rgb = {colours[col][0], colours[col][1], colours[col][2]};
  }
  return n;
}

/// The hits of image rows [row0, row1): each unmasked pixel's nearest surface, kept when it is
/// within range, front-facing and ground, in row-major pixel order.
void cast_rows(const CastSetup& s, int row0, int row1, CastScratch& scratch, TileResult& out) {
  const MeshView& view = *s.view;
  PixelSurface* const surfaces = scratch.surfaces.data();
  view.nearest_surfaces(row0, row1, surfaces);
  CastStats counts;
  for (int row = row0; row < row1; ++row) {
    const std::size_t n =
        cast_row(s, row, surfaces + static_cast<std::ptrdiff_t>(row - row0) * view.width(), scratch, counts);
    // Neighbouring pixels often land in the same cell: a hit is merged into the one before it
    // when they do, by the de-duplication's own rule (the smaller footprint; on a tie the
    // earlier), which gives the same samples as keeping both and more than halves the
    // de-duplication's input.
    for (std::size_t i = 0; i < n; ++i) {
      const RawHit& hit = scratch.row_hits[i];
      if (!out.hits.empty() && out.hits.back().gcol == hit.gcol && out.hits.back().grow == hit.grow) {
        RawHit& kept = out.hits.back();
        if (hit.footprint_q < kept.footprint_q) kept = hit;
        continue;
      }
      out.hits.push_back(hit);
    }
  }
  add_stats(out.stats, counts);
}

/// One band's hits bucketed by lattice row (a stable counting sort over the band's own rows).
struct BandRows {
  std::int32_t grow0 = 0, grow1 = -1;  // the band's lattice rows, inclusive
  std::vector<std::uint32_t> start;    // per row of [grow0, grow1], into `hits`; one more at the end
  std::vector<const RawHit*> hits;
};

BandRows bucket_by_row(const std::vector<RawHit>& hits) {
  BandRows out;
  if (hits.empty()) return out;
  std::int32_t lo = std::numeric_limits<std::int32_t>::max(), hi = std::numeric_limits<std::int32_t>::min();
  for (const RawHit& h : hits) {
    lo = std::min(lo, h.grow);
    hi = std::max(hi, h.grow);
  }
  out.grow0 = lo;
  out.grow1 = hi;
  out.start.assign(static_cast<std::size_t>(hi - lo) + 2, 0);
  for (const RawHit& h : hits) ++out.start[static_cast<std::size_t>(h.grow - lo) + 1];
  for (std::size_t r = 1; r < out.start.size(); ++r) out.start[r] += out.start[r - 1];
  out.hits.resize(hits.size());
  std::vector<std::uint32_t> fill(out.start.begin(), out.start.end() - 1);
  for (const RawHit& h : hits) out.hits[fill[static_cast<std::size_t>(h.grow - lo)]++] = &h;
  return out;
}

/// The best hit of each cell of lattice row `grow` among the bands' hits, in band order then in
/// each band's order (the first wins a tie), appended to `row` in column order. `best` (indexed
/// by gcol - cmin) is all null on entry and on return.
void reduce_row(const std::vector<BandRows>& bands, std::int32_t grow, std::int32_t cmin,
                std::vector<const RawHit*>& best, std::vector<HitSample>& row) {
  std::int32_t lo = std::numeric_limits<std::int32_t>::max(), hi = std::numeric_limits<std::int32_t>::min();
  for (const BandRows& band : bands) {
    if (grow < band.grow0 || grow > band.grow1) continue;
    const auto k = static_cast<std::size_t>(grow - band.grow0);
    for (std::uint32_t i = band.start[k]; i < band.start[k + 1]; ++i) {
      const RawHit* h = band.hits[i];
      const RawHit*& slot = best[static_cast<std::size_t>(h->gcol - cmin)];
      if (slot == nullptr || h->footprint_q < slot->footprint_q) slot = h;
      lo = std::min(lo, h->gcol);
      hi = std::max(hi, h->gcol);
    }
  }
  for (std::int32_t c = lo; c <= hi; ++c) {
    const RawHit*& slot = best[static_cast<std::size_t>(c - cmin)];
    if (slot == nullptr) continue;
    row.push_back({slot->gcol, slot->footprint_q, slot->rgb});
    slot = nullptr;
  }
}

/// One sample per cell (the smallest footprint; on a tie the first in row-major pixel order),
/// sorted by (grow, gcol). Every step runs in parallel: each band's hits are bucketed by lattice
/// row on their own, then each lattice row is reduced over the bands (in band order, so the
/// order of the hits is the image's), then the rows are copied into place.
void deduplicate(const std::vector<TileResult>& tiles, ImageHits& out) {
  std::vector<BandRows> bands(tiles.size());
  oneapi::tbb::parallel_for(std::size_t{0}, tiles.size(),
                            [&](std::size_t b) { bands[b] = bucket_by_row(tiles[b].hits); });
  std::int32_t rmin = std::numeric_limits<std::int32_t>::max(),
               rmax = std::numeric_limits<std::int32_t>::min();
  std::int32_t cmin = rmin, cmax = rmax;
  for (std::size_t b = 0; b < tiles.size(); ++b) {
    if (tiles[b].hits.empty()) continue;
    rmin = std::min(rmin, bands[b].grow0);
    rmax = std::max(rmax, bands[b].grow1);
    for (const RawHit& h : tiles[b].hits) {
      cmin = std::min(cmin, h.gcol);
      cmax = std::max(cmax, h.gcol);
    }
  }
  if (rmin > rmax) {
    out.rows = {0};
    return;
  }
  const auto height = static_cast<std::size_t>(rmax - rmin) + 1;
  const auto width = static_cast<std::size_t>(cmax - cmin) + 1;
  // The per-cell scratch is one array per worker thread, reset cell by cell as a row is emitted
  // (allocating and zeroing it per row cost more than the reduction itself).
  std::vector<std::vector<HitSample>> rows(height);
  oneapi::tbb::enumerable_thread_specific<std::vector<const RawHit*>> scratch(
      [width] { return std::vector<const RawHit*>(width, nullptr); });
  oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, height),
                            [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
                              std::vector<const RawHit*>& best = scratch.local();
                              for (std::size_t r = range.begin(); r != range.end(); ++r)
                                reduce_row(bands, rmin + static_cast<std::int32_t>(r), cmin, best, rows[r]);
                            });
  out.grow0 = rmin;
  out.rows.assign(height + 1, 0);
  for (std::size_t r = 0; r < height; ++r)
    out.rows[r + 1] = out.rows[r] + static_cast<std::uint32_t>(rows[r].size());
  out.samples.resize(out.rows[height]);
  oneapi::tbb::parallel_for(std::size_t{0}, height, [&](std::size_t r) {
    std::copy(rows[r].begin(), rows[r].end(), out.samples.begin() + out.rows[r]);
  });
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

ImageHits cast_image(const TriangleMesh& city_mesh, const CameraImage& image, const GroundRaster* raster,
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
  const MeshView view(city_mesh, camera, city_SE3_cam, options.min_range_m, options.max_range_m);
  CastSetup setup;
  setup.view = &view;
  setup.image = &image;
  setup.raster = raster;
  setup.options = &options;
  setup.lattice = &lattice;
  setup.city_R_cam = city_SE3_cam.rotation();
  setup.centre = city_SE3_cam.translation();
  setup.focal = std::sqrt(camera.fx() * camera.fy());

  const int bands = (camera.height() + kCastBandRows - 1) / kCastBandRows;
  std::vector<TileResult> results(static_cast<std::size_t>(bands));
  oneapi::tbb::enumerable_thread_specific<CastScratch> scratch([&camera] {
    CastScratch s;
    const auto width = static_cast<std::size_t>(camera.width());
    s.surfaces.resize(kCastBandRows * width);
    s.row_hits.resize(width);
    return s;
  });
  oneapi::tbb::parallel_for(0, bands, [&](int band) {
    const int row0 = band * kCastBandRows;
    const int row1 = std::min(camera.height(), row0 + kCastBandRows);
    TileResult& result = results[static_cast<std::size_t>(band)];
    result.hits.reserve(static_cast<std::size_t>(row1 - row0) * camera.width());
    cast_rows(setup, row0, row1, scratch.local(), result);
  });
  ImageHits out;
  out.camera_index = image.camera_index;
  out.sequence = image.sequence;
  deduplicate(results, out);
  if (stats != nullptr) {
    for (const TileResult& r : results) add_stats(*stats, r.stats);
    stats->cells += out.samples.size();
  }
  return out;
}

namespace {

const TriangleMesh& checked(const TriangleMesh& mesh) {
  TBV_CHECK(!mesh.empty(), "ground mesh", "the mesh has no triangles");
  TBV_CHECK(has_valid_indices(mesh), "ground mesh", "a triangle names a vertex that does not exist");
  for (std::size_t i = 0; i < mesh.vertices.size(); ++i)
    TBV_CHECK(mesh.vertices[i].allFinite(), "ground mesh", "vertex {} is not finite", i);
  return mesh;
}

}  // namespace

OrthoImageRenderer::OrthoImageRenderer(const TriangleMesh& city_mesh, const OrthoOptions& options,
                                       const BevCanvasSpec& spec, const GroundRaster* raster)
    : options_(options), spec_(snapped(spec)), raster_(raster), mesh_(checked(city_mesh)) {
  // Only the inverse mode traces rays (its occlusion test); the raycast mode rasterises.
  if (options_.mode == OrthoMode::inverse) {
    scene_ = std::make_unique<EmbreeScene>(mesh_);
    inverse_ = std::make_unique<InverseProjector>(mesh_, *scene_, options_,
                                                  options_.ground_filter ? raster_ : nullptr);
  }
}

OrthoImageRenderer::~OrthoImageRenderer() = default;

void OrthoImageRenderer::add_image(CameraImage image) {
  const auto capacity = static_cast<std::size_t>(options_.ring_buffer_per_camera);
  if (options_.mode == OrthoMode::raycast) {
    const auto start = std::chrono::steady_clock::now();
    ImageHits hits = cast_image(mesh_, image, raster_, options_, spec_, &cast_stats_);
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
