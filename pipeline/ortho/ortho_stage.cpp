#include "ortho/ortho_stage.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>
#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/parallel_invoke.h>
#include <oneapi/tbb/parallel_reduce.h>
#include <oneapi/tbb/task_group.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <optional>

#include "core/bad_images.h"
#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/progress.h"
#include "formats/camera_image.h"
#include "formats/image_io.h"
#include "log/ingest_shard.h"
#include "map/ground_raster.h"
#include "ortho/ego_mask.h"
#include "ortho/ground_mesh.h"
#include "ortho/hole_fill.h"
#include "ortho/ortho_renderer.h"
#include "render/bev_canvas.h"
#include "render/stage_support.h"

namespace tbv {
namespace {

using nlohmann::json;

constexpr int kPreviewPanelPx = 500;
constexpr int kGroundSampleStep = 4;  // ground coverage statistics use every 4th pixel per axis

/// Fractions of the canvas with mesh ground under the pixel centre, and of those the valid ones
/// (sampled on a kGroundSampleStep lattice).
std::pair<double, double> ground_coverage(const GroundMeshHeights& heights, const BevCanvas& canvas,
                                          const cv::Mat& valid) {
  struct Counts {
    std::size_t samples = 0, ground = 0, ground_valid = 0;
  };
  // Integer counts: the sum does not depend on how the rows are split.
  const int rows = (valid.rows + kGroundSampleStep - 1) / kGroundSampleStep;
  const Counts n = oneapi::tbb::parallel_reduce(
      oneapi::tbb::blocked_range<int>(0, rows), Counts{},
      [&](const oneapi::tbb::blocked_range<int>& range, Counts acc) {
        for (int k = range.begin(); k != range.end(); ++k) {
          const int r = k * kGroundSampleStep;
          for (int c = 0; c < valid.cols; c += kGroundSampleStep) {
            ++acc.samples;
            const Eigen::Vector2d xy = canvas.pixel_centre_to_city(c, r);
            if (std::isnan(heights.height_at(xy.x(), xy.y()))) continue;
            ++acc.ground;
            if (valid.at<std::uint8_t>(r, c) != kValidNever) ++acc.ground_valid;
          }
        }
        return acc;
      },
      [](Counts a, const Counts& b) {
        a.samples += b.samples;
        a.ground += b.ground;
        a.ground_valid += b.ground_valid;
        return a;
      });
  return {static_cast<double>(n.ground) / static_cast<double>(n.samples),
          n.ground == 0 ? 0.0 : static_cast<double>(n.ground_valid) / static_cast<double>(n.ground)};
}

fs::path resolve_mask_dir(const Config& config, const std::string& mask_dir) {
  if (mask_dir.empty()) return {};
  const fs::path dir(mask_dir);
  if (dir.is_absolute()) return dir;
  const fs::path beside_config = fs::path(config.origin()).parent_path() / dir;
  if (fs::is_directory(beside_config)) return beside_config;
  return default_config_path().parent_path() / dir;
}

double mesh_cell_m(const fs::path& groundmesh_dir) {
  const fs::path path = groundmesh_dir / "mesh.json";
  try {
    return json::parse(read_file(path)).at("cell_m").get<double>();
  } catch (const json::exception& e) {
    fail(path.string(), "cannot read cell_m ({})", e.what());
  }
}

/// Per camera: its calibration for the images it delivers, chosen on its first image.
struct CameraSetup {
  int order = 0;
  int scale = 1;
  cv::Size full_size;
  PinholeCamera camera;  // for the decoded size
  cv::Mat mask;
};

class CameraSetups {
 public:
  CameraSetups(const IngestShard& shard, const OrthoOptions& options, double resolution,
               std::map<std::string, EgoMaskPolygon> masks)
      : shard_(shard), options_(options), resolution_(resolution), masks_(std::move(masks)) {}

  /// The setup for `camera`'s image whose header says `size` (decided once per camera and size).
  const CameraSetup& get(const std::string& camera, cv::Size size) { return entry(camera, size); }

  /// Finalises the camera for the decoded size (DCT scaling rounds sizes up).
  const CameraSetup& decoded(const std::string& camera, cv::Size full_size, cv::Size decoded_size) {
    CameraSetup& s = entry(camera, full_size);
    if (s.mask.empty() || s.mask.size() != decoded_size) {
      if (decoded_size != full_size)
        s.camera = s.camera.scaled(static_cast<double>(decoded_size.width) / full_size.width);
      TBV_CHECK(s.camera.width() == decoded_size.width && s.camera.height() == decoded_size.height, camera,
                "decoded size {}x{} does not match the scaled camera", decoded_size.width,
                decoded_size.height);
      const auto m = masks_.find(camera);
      s.mask =
          m != masks_.end() ? m->second.rasterize(decoded_size) : cv::Mat(decoded_size, CV_8U, cv::Scalar(0));
    }
    return s;
  }

 private:
  CameraSetup& entry(const std::string& camera, cv::Size size) {
    const auto key = std::make_pair(camera, std::make_pair(size.width, size.height));
    auto it = setups_.find(key);
    if (it != setups_.end()) return it->second;
    CameraSetup s;
    s.order = camera_order_index(camera, shard_.required_cameras);
    const PinholeCamera calibrated = shard_.camera(camera);
    const double factor = static_cast<double>(size.width) / calibrated.width();
    const PinholeCamera full = std::abs(factor - 1.0) < 1e-9 ? calibrated : calibrated.scaled(factor);
    TBV_CHECK(full.width() == size.width && full.height() == size.height, camera,
              "image is {}x{} but the calibration ({}x{}) does not scale to it", size.width, size.height,
              calibrated.width(), calibrated.height());
    s.scale = decode_scale_for(full, options_, resolution_);
    s.full_size = size;
    s.camera = full;  // replaced by the decoded size on first decode (see decoded())
    it = setups_.emplace(key, std::move(s)).first;
    return it->second;
  }

  const IngestShard& shard_;
  OrthoOptions options_;
  double resolution_;
  std::map<std::string, EgoMaskPolygon> masks_;
  std::map<std::pair<std::string, std::pair<int, int>>, CameraSetup> setups_;
};

struct DecodedImage {
  std::string camera;
  std::int64_t timestamp_ns = 0;
  cv::Size full_size;
  cv::Mat rgb;
};

cv::Mat to_rgb(const cv::Mat& image) {
  if (image.channels() == 3) return image;
  cv::Mat rgb;
  cv::cvtColor(image, rgb, cv::COLOR_GRAY2RGB);
  return rgb;
}

cv::Mat panel(const cv::Mat& image) {
  cv::Mat out;
  cv::resize(to_rgb(image), out, cv::Size(kPreviewPanelPx, kPreviewPanelPx), 0, 0, cv::INTER_AREA);
  return out;
}

void write_preview(const StageContext& context, std::int64_t ts, const OrthoImage& ortho) {
  const fs::path map_path = context.stage_dir("rasterize") / fmt::format("{}.map.png", ts);
  std::vector<cv::Mat> panels{panel(ortho.rgb)};
  if (fs::exists(map_path)) {
    const cv::Mat map = panel(image::read_image(map_path));
    cv::Mat blend;
    cv::addWeighted(panels[0], 0.5, map, 0.5, 0.0, blend);
    panels.push_back(map);
    panels.push_back(blend);
  } else {
    panels.push_back(panel(ortho.valid));
  }
  cv::Mat strip;
  cv::hconcat(panels, strip);
  image::write_png(context.staging_dir / "preview" / fmt::format("{}.png", ts), strip, 6);
}

}  // namespace

const std::vector<std::string>& ring_camera_order() {
  static const std::vector<std::string> order{"ring_rear_left",    "ring_side_left",   "ring_front_left",
                                              "ring_front_center", "ring_front_right", "ring_side_right",
                                              "ring_rear_right"};
  return order;
}

int camera_order_index(const std::string& camera, const std::vector<std::string>& cameras) {
  const auto& order = ring_camera_order();
  const auto it = std::find(order.begin(), order.end(), camera);
  if (it != order.end()) return static_cast<int>(it - order.begin());
  const auto jt = std::find(cameras.begin(), cameras.end(), camera);
  return static_cast<int>(order.size()) + static_cast<int>(jt - cameras.begin());
}

std::string sensor_file_name(std::int64_t timestamp_ns, const std::string& output_format) {
  return fmt::format("{}.sensor.{}", timestamp_ns, output_format);
}

std::string OrthoStage::description() const {
  return "Renders the BEV sensor image <ts>.sensor.jpg (+ <ts>.valid.png) of every frame from the ring "
         "buffers of "
         "camera images, by ray casting onto the ground mesh (ortho.mode: raycast) or by inverse projection "
         "(ortho.mode: inverse).";
}

void OrthoStage::add_options(CLI::App& app) {
  app.add_flag(
      "--preview", preview_,
      "Also write preview/<ts>.png: sensor | map | 50% blend (needs rasterize), else sensor | valid mask");
}

namespace {

/// What the stage reads before its first cast: the ingest shard, the ground mesh, the ground
/// raster of the ground filter and the ego masks.
struct OrthoInputs {
  IngestShard shard;
  OrthoOptions options;
  BevCanvasSpec spec;
  double cell_m = 0.0;
  TriangleMesh mesh;
  std::optional<GroundRaster> ground;
  std::map<std::string, EgoMaskPolygon> masks;
};

/// Reads the upstream outputs (ingest, groundmesh) and the log's own inputs; appends the digests
/// of the log files it reads to `inputs`.
OrthoInputs load_ortho_inputs(const StageContext& context, std::vector<FileDigest>& inputs) {
  OrthoInputs in;
  in.shard = load_ingest_shard(context.stage_dir("ingest"));
  TBV_CHECK(in.shard.cameras_present, context.log_id,
            "the log has no camera images (cameras_present: false in log.json): nothing to render");
  in.options = OrthoOptions::from_config(context.config);
  in.spec = BevCanvasSpec::from_config(context.config);
  // Every frame on one lattice of pixel centres, whatever bev.centre_rule says (docs/stages/ortho.md).
  in.spec.centre_rule = CentreRule::Snapped;
  const fs::path groundmesh_dir = context.stage_dir("groundmesh");
  in.cell_m = mesh_cell_m(groundmesh_dir);
  in.mesh = load_ground_mesh(groundmesh_dir / "mesh.drc", in.cell_m);
  if (in.options.ground_filter) {
    in.ground = load_shard_ground_raster(context, in.shard, inputs);
    if (!in.ground)
      spdlog::warn("{}: no ground raster in the shard: the ground filter is off", context.log_id);
  }
  in.masks = load_ego_masks(resolve_mask_dir(context.config, in.options.mask_dir), in.shard.required_cameras);
  return in;
}

/// A camera's image of a cast, its file present.
struct CastImage {
  std::string camera;
  ShardImage image;
};

/// A cast's images as read and decoded: per image its header size and pixels, or why it is bad.
struct DecodedCast {
  std::vector<cv::Size> sizes;
  std::vector<cv::Mat> images;
  std::vector<std::optional<Error>> bad;
};

/// The casts of one log in sweep order: the renderer's ring buffers, the frame whose files are
/// being encoded, and the counts for frames.json and the summary.
class OrthoCasts {
 public:
  OrthoCasts(const StageContext& context, const OrthoInputs& in, bool preview,
             std::vector<FileDigest>& inputs)
      : context_(context),
        in_(in),
        preview_(preview),
        inputs_(inputs),
        mesh_heights_(in.mesh, in.cell_m),
        setups_(in.shard, in.options, in.spec.resolution_m_per_px, in.masks),
        renderer_(in.mesh, in.options, in.spec, in.ground ? &*in.ground : nullptr),
        progress_(fmt::format("ortho {}", context.log_id), in.shard.frames.size()),
        bad_images_(bad_image_policy(context.config)) {
    for (const ShardFrame& f : in.shard.frames) frame_of_sweep_[f.sweep_index] = &f;
  }

  /// One cast: its images into the ring buffers, then the frame of this sweep if it is one.
  void cast(std::size_t sweep_index) {
    ++casts_;
    buffer_images(present_images(in_.shard.sweeps[sweep_index]));
    const auto frame = frame_of_sweep_.find(sweep_index);
    if (frame != frame_of_sweep_.end()) render_frame(*frame->second);
  }

  /// Waits for the last frame's files.
  void finish() {
    encoder_.wait();
    renderer_.times().encode_ms += encode_ms_;
  }

  /// frames.json, with the casting range (null = no cut) and the gap filling the frames were made with.
  void write_frames_json() const {
    const OrthoOptions& options = in_.options;
    json doc = {{"format", kOrthoFramesFormat},
                {"log_id", context_.log_id},
                {"mode", to_string(options.mode)},
                {"output_format", options.output_format},
                {"canvas",
                 {{"size_px", BevCanvas(Eigen::Vector2d::Zero(), in_.spec).size_px()},
                  {"resolution_m_per_px", in_.spec.resolution_m_per_px},
                  {"half_extent_m", in_.spec.half_extent_m}}},
                {"casts", casts_},
                {"images_used", images_used_},
                {"images_missing", images_missing_},
                {"images_bad", skipped_images_.count()},
                {"frames", frames_}};
    doc["max_range_m"] = std::isfinite(options.max_range_m) ? json(options.max_range_m) : json(nullptr);
    doc["fill"] = to_string(options.fill);
    write_file_atomic(context_.staging_dir / kOrthoFramesFile, doc.dump(2) + "\n");
  }

  /// The record's summary and the summary line (coverage, and the phase times per frame).
  void summarise(StageOutcome& outcome) {
    const double n = std::max<double>(1.0, static_cast<double>(frames_.size()));
    const PhaseTimes& t = renderer_.times();
    const CastStats& cs = renderer_.cast_stats();
    outcome.summary = {{"frames", frames_.size()},
                       {"casts", casts_},
                       {"images", images_used_},
                       {"images_missing", images_missing_},
                       {"mode", to_string(in_.options.mode)},
                       {"mean_valid_fraction", coverage_sum_ / n},
                       {"rays", cs.rays},
                       {"ground_hits", cs.hits}};
    skipped_images_.add_to_summary(outcome.summary);
    outcome.summary_line = fmt::format(
        "{} frames from {} casts ({} images), mean coverage {:.1f}%; per frame: decode {:.0f} ms, cast "
        "{:.0f} "
        "ms, aggregate {:.0f} ms, fill {:.0f} ms, encode {:.0f} ms",
        frames_.size(), casts_, images_used_, 100.0 * coverage_sum_ / n, t.decode_ms / n, t.cast_ms / n,
        t.aggregate_ms / n, t.fill_ms / n, t.encode_ms / n);
  }

 private:
  /// The sweep's images whose files exist (a missing one is counted and skipped), in ring-camera
  /// order: the order they are cast in.
  std::vector<CastImage> present_images(const ShardSweep& sweep) {
    std::vector<CastImage> present;
    for (const auto& [camera, image] : sweep.images) {
      if (!image) continue;
      if (!fs::exists(context_.log_dir / image->path)) {
        spdlog::warn("{}: {} is missing: camera skipped for this sweep", context_.log_id, image->path);
        ++images_missing_;
        continue;
      }
      present.push_back({camera, *image});
    }
    const auto& cameras = in_.shard.required_cameras;
    std::sort(present.begin(), present.end(), [&](const CastImage& a, const CastImage& b) {
      return camera_order_index(a.camera, cameras) < camera_order_index(b.camera, cameras);
    });
    return present;
  }

  /// Reads the images and decodes them in parallel (one image per task). Every image is checked
  /// completely (image::decode_camera_jpeg); one that fails is marked bad, not thrown, so that
  /// buffer_images applies images.bad_image in camera order.
  DecodedCast decode(const std::vector<CastImage>& images) {
    const std::size_t count = images.size();
    DecodedCast out{std::vector<cv::Size>(count), std::vector<cv::Mat>(count),
                    std::vector<std::optional<Error>>(count)};
    std::vector<std::string> bytes(count);
    std::vector<cv::Size> calibrated(count);
    for (std::size_t k = 0; k < count; ++k) {
      const fs::path path = context_.log_dir / images[k].image.path;
      bytes[k] = read_file(path);
      inputs_.push_back(digest_file(path, context_.log_dir));
      const PinholeCamera camera = in_.shard.camera(images[k].camera);
      calibrated[k] = cv::Size(camera.width(), camera.height());
      try {
        out.sizes[k] = image::check_camera_jpeg_header(bytes[k], path.string(), calibrated[k], true);
      } catch (const Error& e) {
        out.bad[k] = e;
      }
    }
    std::vector<int> scales(count, 1);
    for (std::size_t k = 0; k < count; ++k)
      if (!out.bad[k]) scales[k] = setups_.get(images[k].camera, out.sizes[k]).scale;
    const auto decode_start = std::chrono::steady_clock::now();
    oneapi::tbb::parallel_for(std::size_t{0}, count, [&](std::size_t k) {
      if (out.bad[k]) return;
      try {
        out.images[k] = image::decode_camera_jpeg(
            bytes[k], (context_.log_dir / images[k].image.path).string(), calibrated[k], true, scales[k]);
      } catch (const Error& e) {
        out.bad[k] = e;
      }
    });
    renderer_.times().decode_ms += ms_since(decode_start);
    return out;
  }

  /// Adds the cast's images to the ring buffers in camera order. A bad image fails the log, or
  /// under images.bad_image: skip is left out of the ring buffer and counted.
  void buffer_images(const std::vector<CastImage>& images) {
    DecodedCast decoded = decode(images);
    for (std::size_t k = 0; k < images.size(); ++k) {
      if (decoded.bad[k]) {
        if (bad_images_ == BadImagePolicy::FailLog) throw *decoded.bad[k];
        spdlog::warn("{}: {}: image left out (images.bad_image: skip)", context_.log_id,
                     decoded.bad[k]->what());
        skipped_images_.add(images[k].image.path, decoded.bad[k]->problem());
        continue;
      }
      const CameraSetup& setup =
          setups_.decoded(images[k].camera, decoded.sizes[k], decoded.images[k].size());
      CameraImage image;
      image.camera_index = setup.order;
      image.sequence = casts_;
      image.timestamp_ns = images[k].image.timestamp_ns;
      image.camera = setup.camera;
      image.city_SE3_ego = in_.shard.city_SE3_ego(image.timestamp_ns);
      image.rgb = std::move(decoded.images[k]);
      image.mask = setup.mask;
      renderer_.add_image(std::move(image));
      ++images_used_;
    }
  }

  /// Renders the frame from the ring buffers, hands its files to the encoder and records its
  /// coverage in frames.json.
  void render_frame(const ShardFrame& frame) {
    const Eigen::Vector2d ego = frame_ego_xy(frame);
    auto ortho = std::make_shared<const OrthoImage>(renderer_.render(ego));
    const std::string sensor_name = sensor_file_name(frame.timestamp_ns, in_.options.output_format);
    const std::string valid_name = fmt::format("{}.valid.png", frame.timestamp_ns);
    encode(ortho, sensor_name, valid_name, frame.timestamp_ns);
    const double total = static_cast<double>(ortho->rgb.total());
    const auto [ground_fraction, valid_of_ground] =
        ground_coverage(mesh_heights_, BevCanvas(ego, in_.spec), ortho->valid);
    coverage_sum_ += ortho->valid_fraction();
    frames_.push_back({{"index", frame.index},
                       {"timestamp_ns", frame.timestamp_ns},
                       {"sensor", sensor_name},
                       {"valid", valid_name},
                       {"casts_so_far", casts_},
                       {"warmed_up", casts_ >= static_cast<std::uint32_t>(in_.shard.settings.warmup_casts)},
                       {"images_in_buffer", renderer_.buffered_images()},
                       {"observed_fraction", static_cast<double>(ortho->observed) / total},
                       {"filled_fraction", static_cast<double>(ortho->filled) / total},
                       {"valid_fraction", ortho->valid_fraction()},
                       {"ground_fraction", ground_fraction},
                       {"valid_of_ground_fraction", valid_of_ground}});
    progress_.step(fmt::format("{:.1f}% observed, {:.1f}% filled, {:.1f}% of the ground",
                               100.0 * ortho->observed / total, 100.0 * ortho->filled / total,
                               100.0 * valid_of_ground));
  }

  /// Encodes and writes the frame's files while the next casts are made (one frame in flight):
  /// with two threads the encode is no serial tail. Nothing it writes is read back.
  void encode(std::shared_ptr<const OrthoImage> ortho, std::string sensor_name, std::string valid_name,
              std::int64_t ts) {
    encoder_.wait();
    encoder_.run([this, ortho = std::move(ortho), sensor_name = std::move(sensor_name),
                  valid_name = std::move(valid_name), ts] {
      const auto encode_start = std::chrono::steady_clock::now();
      oneapi::tbb::parallel_invoke(
          [&] {
            if (in_.options.output_format == "png")
              image::write_png(context_.staging_dir / sensor_name, ortho->rgb);
            else
              image::write_jpeg(context_.staging_dir / sensor_name, ortho->rgb, in_.options.jpeg_quality);
          },
          [&] { image::write_png(context_.staging_dir / valid_name, ortho->valid, 1); });
      encode_ms_ += ms_since(encode_start);
      if (preview_) write_preview(context_, ts, *ortho);
    });
  }

  const StageContext& context_;
  const OrthoInputs& in_;
  const bool preview_;
  std::vector<FileDigest>& inputs_;
  const GroundMeshHeights mesh_heights_;
  CameraSetups setups_;
  OrthoImageRenderer renderer_;
  Progress progress_;
  const BadImagePolicy bad_images_;
  std::map<std::size_t, const ShardFrame*> frame_of_sweep_;
  std::uint32_t casts_ = 0;
  std::size_t images_used_ = 0, images_missing_ = 0;
  SkippedImages skipped_images_;
  double coverage_sum_ = 0.0;
  json frames_ = json::array();
  double encode_ms_ = 0.0;  // written by the encoder task only; read after its last wait()
  oneapi::tbb::task_group encoder_;
};

}  // namespace

StageOutcome OrthoStage::run(const StageContext& context) {
  StageOutcome outcome;
  const OrthoInputs in = load_ortho_inputs(context, outcome.inputs);
  if (preview_) fs::create_directories(context.staging_dir / "preview");
  OrthoCasts casts(context, in, preview_, outcome.inputs);
  for (std::size_t si = 0; si < in.shard.sweeps.size(); ++si)
    if (in.shard.sweeps[si].is_cast) casts.cast(si);
  casts.finish();
  casts.write_frames_json();
  casts.summarise(outcome);
  return outcome;
}

}  // namespace tbv
