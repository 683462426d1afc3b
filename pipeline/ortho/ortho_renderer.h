#pragma once
// The BEV sensor image (orthoimage) of a frame from the ring buffers of camera images
// (docs/method.md §4; docs/stages/ortho.md). Two modes:
//
//  * raycast (the TbV method, improved): every unmasked pixel of an image is cast ONCE when the
//    image enters its camera's ring buffer (the nearest front-facing surface through each pixel
//    centre within max_range_m, found by rasterising the mesh into the image, mesh_view.h; ground
//    filter); the hits are kept as
//    a compact per-image list of BEV lattice cells (one sample per cell, the best view of that
//    image) and every frame just aggregates the lists that are in the buffers;
//  * inverse: every BEV pixel's ground point (height from the mesh rasterised onto the canvas)
//    is projected into every buffered image and sampled bilinearly, with an Embree occlusion
//    test and 64x64 tile frustum culling (inverse_projection.h).
//
// In both modes a BEV pixel observed by several images takes the BEST view: the smallest ground
// footprint of the image pixel, then the most recent cast, then the fixed camera order
// (ObservationKey). The key is a total order over (image, pixel), so the result does not depend
// on the order work is done in, and all parallel loops write disjoint pixels: the output is
// byte-identical for any thread count.
//
// BEV placement goes through render/bev_canvas.h only: a hit's cell is found with a BevCanvas
// (snapped rule, so all canvases share one lattice) and stored as global lattice indices; a
// frame's canvas maps them back with its own centre index.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "core/options.h"
#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"
#include "geometry/triangle_mesh.h"
#include "map/ground_raster.h"
#include "ortho/embree_scene.h"
#include "ortho/ring_buffer.h"
#include "render/bev_canvas.h"

namespace tbv {

class Config;

enum class OrthoMode : std::uint8_t { raycast, inverse };
OrthoMode parse_ortho_mode(const std::string& name, const std::string& where);
std::string to_string(OrthoMode mode);

/// How gaps in the observed orthoimage are filled (hole_fill.h).
enum class GapFill : std::uint8_t {
  closing,               // bounded: holes of the closing with a (2k+1)^2 square, k = hole_fill_max_px
  linear_triangulation,  // the reference: linear over the Delaunay triangulation, inside the hull
};
GapFill parse_gap_fill(const std::string& name, const std::string& where);
std::string to_string(GapFill fill);

/// Margin of the `crop` range rule over the crop's corner distance sqrt(2) * bev.half_extent_m:
/// a camera sits up to ~2 m from the ego origin and ~2 m above the ground, its image may be up to
/// 25 ms off the frame's sweep (< 1 m of motion), and terrain relief adds a little more.
inline constexpr double kCropRangeMarginM = 5.0;

/// The `ortho:` config section.
struct OrthoOptions {
  OrthoMode mode = OrthoMode::raycast;
  int ring_buffer_per_camera = option_default<int>("ortho.ring_buffer_per_camera");
  // camera centre -> ground point, Euclidean (3-D). ortho.max_range_m: crop (default) = every
  // point of the frame's crop is in range, sqrt(2) * bev.half_extent_m + kCropRangeMarginM
  // (33.3 m at 20 m); none = +infinity (no cut: the ground mesh bounds the rays, as in the
  // reference); or a number of metres.
  double max_range_m = std::sqrt(2.0) * 20.0 + kCropRangeMarginM;  // crop at the default canvas
  double min_range_m =
      option_default<double>("ortho.min_range_m");  // tnear: hits at or behind the camera are impossible
  double ground_filter_threshold_m = option_default<double>("ortho.ground_filter_threshold_m");
  bool ground_filter = option_default<bool>("ortho.ground_filter");  // needs a GroundRaster
  GapFill fill = GapFill::closing;
  int hole_fill_max_px = option_default<int>("ortho.hole_fill_max_px");  // closing: 0 = no hole filling
  std::string output_format = option_default<std::string>("ortho.output_format");  // jpg | png
  int jpeg_quality = option_default<int>("ortho.jpeg_quality");
  int decode_scale = option_default<int>(
      "ortho.decode_scale");  // 0 = auto per camera (see decode_scale_for), else 1, 2, 4, 8
  std::string mask_dir =
      option_default<std::string>("ortho.mask_dir");  // relative to the config file's folder; "" = no masks
  double occlusion_epsilon_m = option_default<double>(
      "ortho.occlusion_epsilon_m");  // inverse: the occlusion ray stops this short of the point

  static OrthoOptions from_config(const Config& config);
};

/// The DCT scale denominator (1, 2, 4, 8) for a camera when options.decode_scale is 0: the largest
/// s whose scaled pixel still resolves the BEV lattice everywhere it is used, i.e. whose lateral
/// footprint at the farthest range, s * max_range / f, is at most the BEV resolution. At TbV's
/// sizes (f = 1686 front, 842 ring at half resolution) and 2 cm / 25 m this is 1 for every camera.
int decode_scale_for(const PinholeCamera& full_camera, const OrthoOptions& options, double bev_resolution_m);

/// One camera image entering the ring buffers.
struct CameraImage {
  int camera_index = 0;        // position in the fixed camera order (the last tie-break)
  std::uint32_t sequence = 0;  // cast number (larger = more recent; the second tie-break)
  std::int64_t timestamp_ns = 0;
  PinholeCamera camera;  // intrinsics for THIS image's size (scaled if needed)
  SE3 city_SE3_ego;      // pose at the image timestamp
  cv::Mat rgb;           // CV_8UC3, RGB
  cv::Mat mask;          // CV_8U, 255 = ego body (never used); empty = none

  SE3 city_SE3_camera() const { return city_SE3_ego * camera.ego_SE3_camera(); }
};

/// The selection key of one observation; SMALLER is better. Bits: footprint (16) | inverted
/// sequence (32) | camera index (8). Unique per image, so a pixel's best is order-independent.
using ObservationKey = std::uint64_t;
inline constexpr ObservationKey kNoObservation = ~ObservationKey{0};
/// footprint in metres, quantised to 0.01 mm steps and clamped to 16 bits (0.655 m).
/// Inline, as the next one: both run once per ray hit.
/// std::round (halves away from zero) done by truncation, as on x86-64 without SSE4.1 std::round
/// is a library call: the same result everywhere, as OrthoFootprint.QuantisingMatchesStdRound checks.
inline constexpr double kFootprintStepM = 1e-5;
/// quantise_footprint of a footprint already expressed in steps of kFootprintStepM.
inline std::uint16_t quantise_footprint_steps(double x) {
  if (!(x > -0.5)) return 65535;          // NaN, or a negative value rounding below zero
  if (x >= 65534.5) return 65535;         // rounds to 65535 or more
  auto q = static_cast<std::int32_t>(x);  // toward zero; x - q is exact
  if (x - q >= 0.5) ++q;
  return static_cast<std::uint16_t>(q);
}
inline std::uint16_t quantise_footprint(double footprint_m) {
  return quantise_footprint_steps(footprint_m / kFootprintStepM);
}
ObservationKey observation_key(std::uint16_t footprint_q, std::uint32_t sequence, int camera_index);
/// Ground footprint (m) of an image pixel at distance d whose ray meets the surface with
/// |cos(incidence)| = cos_incidence: d / (f sqrt(cos)), the square root of the footprint area.
inline constexpr double kMinCosIncidence = 1e-6;  // grazing views are clamped to this
inline double pixel_footprint_m(double distance_m, double cos_incidence, double focal_px) {
  return distance_m / (focal_px * std::sqrt(std::max(cos_incidence, kMinCosIncidence)));
}

/// One BEV cell observed by an image (raycast mode): 12 bytes.
struct HitSample {
  std::int32_t gcol = 0;          // global lattice column
  std::uint16_t footprint_q = 0;  // quantise_footprint
  std::array<std::uint8_t, 3> rgb{};
};
static_assert(sizeof(HitSample) <= 12);

/// The cast of one image: samples sorted by (grow, gcol), one per cell; rows[k] is the first
/// sample of global lattice row grow0 + k (rows.back() = samples.size()).
struct ImageHits {
  int camera_index = 0;
  std::uint32_t sequence = 0;
  std::int32_t grow0 = 0;
  std::vector<std::uint32_t> rows;
  std::vector<HitSample> samples;
  std::size_t bytes() const {
    return rows.size() * sizeof(std::uint32_t) + samples.size() * sizeof(HitSample);
  }
};

struct CastStats {
  std::size_t rays = 0;        // unmasked pixels cast
  std::size_t masked = 0;      // pixels skipped by the ego mask
  std::size_t hits = 0;        // nearest front-facing hits within range
  std::size_t back_face = 0;   // nearest hit on a back face (dropped)
  std::size_t not_ground = 0;  // removed by the ground filter
  std::size_t cells = 0;       // unique BEV cells kept
};

/// Global lattice index (gcol, grow) of a city point, computed with `canvas` (snapped rule):
/// gcol = col - h + centre_index.x, grow = row - h - centre_index.y; and the inverse mapping
/// into another canvas.
Eigen::Vector2i lattice_cell(const BevCanvas& canvas, const Eigen::Vector2d& city_xy);
Eigen::Vector2i lattice_to_pixel(const BevCanvas& canvas, std::int32_t gcol, std::int32_t grow);

/// Casts every unmasked pixel centre of `image` onto `city_mesh` (raycast mode). `raster` may be
/// null (no ground filter). Parallel over bands of image rows; the result does not depend on the
/// thread count.
ImageHits cast_image(const TriangleMesh& city_mesh, const CameraImage& image, const GroundRaster* raster,
                     const OrthoOptions& options, const BevCanvasSpec& spec, CastStats* stats = nullptr);

/// A rendered frame. valid: 255 observed, 128 filled from neighbours, 0 never observed.
struct OrthoImage {
  cv::Mat rgb;    // CV_8UC3 RGB, canvas size; black where never observed
  cv::Mat valid;  // CV_8U
  std::size_t observed = 0, filled = 0;
  double observed_fraction() const {
    return static_cast<double>(observed) / static_cast<double>(rgb.total());
  }
  double valid_fraction() const {
    return static_cast<double>(observed + filled) / static_cast<double>(rgb.total());
  }
};

/// Wall-clock phase times (ms), accumulated; never written into outputs.
struct PhaseTimes {
  double decode_ms = 0, cast_ms = 0, aggregate_ms = 0, fill_ms = 0, encode_ms = 0;
};

class OrthoImageRenderer {
 public:
  /// `city_mesh` is the ground mesh (city coordinates); `raster` may be null (no ground filter).
  OrthoImageRenderer(const TriangleMesh& city_mesh, const OrthoOptions& options, const BevCanvasSpec& spec,
                     const GroundRaster* raster = nullptr);
  ~OrthoImageRenderer();

  /// Adds an image to its camera's ring buffer: raycast mode casts it now (once) and keeps only
  /// its hits; inverse mode keeps the image.
  void add_image(CameraImage image);
  /// The orthoimage centred on `ego_xy` from the buffered images (hole filling included).
  OrthoImage render(const Eigen::Vector2d& ego_xy);

  std::size_t buffered_images() const;
  std::size_t buffered_bytes() const;
  const CastStats& cast_stats() const { return cast_stats_; }
  PhaseTimes& times() { return times_; }
  const OrthoOptions& options() const { return options_; }

 private:
  OrthoImage aggregate_hits(const BevCanvas& canvas) const;

  OrthoOptions options_;
  BevCanvasSpec spec_;
  const GroundRaster* raster_;
  TriangleMesh mesh_;                   // before scene_ and inverse_, which refer to it
  std::unique_ptr<EmbreeScene> scene_;  // inverse mode only
  std::unique_ptr<class InverseProjector> inverse_;
  std::map<int, RingBuffer<ImageHits>> hits_;
  std::map<int, RingBuffer<std::shared_ptr<const CameraImage>>> images_;
  CastStats cast_stats_;
  PhaseTimes times_;
};

}  // namespace tbv
