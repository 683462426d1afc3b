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

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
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

StageOutcome OrthoStage::run(const StageContext& context) {
  const IngestShard shard = load_ingest_shard(context.stage_dir("ingest"));
  TBV_CHECK(shard.cameras_present, context.log_id,
            "the log has no camera images (cameras_present: false in log.json): nothing to render");
  const OrthoOptions options = OrthoOptions::from_config(context.config);
  BevCanvasSpec spec = BevCanvasSpec::from_config(context.config);
  spec.centre_rule = CentreRule::Snapped;

  StageOutcome outcome;
  const fs::path groundmesh_dir = context.stage_dir("groundmesh");
  const double cell_m = mesh_cell_m(groundmesh_dir);
  const TriangleMesh mesh = load_ground_mesh(groundmesh_dir / "mesh.drc", cell_m);
  const GroundMeshHeights mesh_heights(mesh, cell_m);
  std::optional<GroundRaster> raster;
  if (options.ground_filter && !shard.files.ground_height.empty() && !shard.files.sim2.empty()) {
    const fs::path npy = context.log_dir / shard.files.ground_height,
                   sim2 = context.log_dir / shard.files.sim2;
    raster = GroundRaster::load(npy, sim2);
    outcome.inputs.push_back(digest_file(npy, context.log_dir));
    outcome.inputs.push_back(digest_file(sim2, context.log_dir));
  } else if (options.ground_filter) {
    spdlog::warn("{}: no ground raster in the shard: the ground filter is off", context.log_id);
  }
  const fs::path mask_dir = resolve_mask_dir(context.config, options.mask_dir);
  CameraSetups setups(shard, options, spec.resolution_m_per_px,
                      load_ego_masks(mask_dir, shard.required_cameras));

  OrthoImageRenderer renderer(mesh, options, spec, raster ? &*raster : nullptr);
  if (preview_) fs::create_directories(context.staging_dir / "preview");
  std::map<std::size_t, const ShardFrame*> frame_of_sweep;
  for (const ShardFrame& f : shard.frames) frame_of_sweep[f.sweep_index] = &f;

  Progress progress(fmt::format("ortho {}", context.log_id), shard.frames.size());
  json frames = json::array();
  std::uint32_t casts = 0;
  std::size_t images_used = 0, images_missing = 0;
  const BadImagePolicy bad_images = bad_image_policy(context.config);
  SkippedImages skipped_images;
  double coverage_sum = 0.0;
  double encode_ms = 0.0;  // written by the encoder task only; read after its last wait()
  oneapi::tbb::task_group encoder;
  for (std::size_t si = 0; si < shard.sweeps.size(); ++si) {
    const ShardSweep& sweep = shard.sweeps[si];
    if (!sweep.is_cast) continue;
    ++casts;
    // Decode this cast's images in parallel (one image per task), then cast them in camera order.
    std::vector<std::pair<std::string, ShardImage>> wanted;
    for (const auto& [camera, image] : sweep.images) {
      if (!image) continue;
      if (!fs::exists(context.log_dir / image->path)) {
        spdlog::warn("{}: {} is missing: camera skipped for this sweep", context.log_id, image->path);
        ++images_missing;
        continue;
      }
      wanted.emplace_back(camera, *image);
    }
    std::sort(wanted.begin(), wanted.end(), [&](const auto& a, const auto& b) {
      return camera_order_index(a.first, shard.required_cameras) <
             camera_order_index(b.first, shard.required_cameras);
    });
    // Every image is checked completely (image::decode_camera_jpeg); one that fails fails the
    // log, or under images.bad_image: skip is left out of the ring buffer and counted.
    std::vector<std::string> bytes(wanted.size());
    std::vector<cv::Size> sizes(wanted.size());
    std::vector<cv::Size> calibrated(wanted.size());
    std::vector<std::optional<Error>> bad(wanted.size());
    for (std::size_t k = 0; k < wanted.size(); ++k) {
      const fs::path path = context.log_dir / wanted[k].second.path;
      bytes[k] = read_file(path);
      outcome.inputs.push_back(digest_file(path, context.log_dir));
      const PinholeCamera camera = shard.camera(wanted[k].first);
      calibrated[k] = cv::Size(camera.width(), camera.height());
      try {
        sizes[k] = image::check_camera_jpeg_header(bytes[k], path.string(), calibrated[k], true);
      } catch (const Error& e) {
        bad[k] = e;
      }
    }
    std::vector<int> scales(wanted.size(), 1);
    for (std::size_t k = 0; k < wanted.size(); ++k)
      if (!bad[k]) scales[k] = setups.get(wanted[k].first, sizes[k]).scale;
    std::vector<cv::Mat> decoded(wanted.size());
    const auto decode_start = std::chrono::steady_clock::now();
    oneapi::tbb::parallel_for(std::size_t{0}, wanted.size(), [&](std::size_t k) {
      if (bad[k]) return;
      try {
        decoded[k] = image::decode_camera_jpeg(bytes[k], (context.log_dir / wanted[k].second.path).string(),
                                               calibrated[k], true, scales[k]);
      } catch (const Error& e) {
        bad[k] = e;
      }
    });
    renderer.times().decode_ms += ms_since(decode_start);
    for (std::size_t k = 0; k < wanted.size(); ++k) {
      if (bad[k]) {
        if (bad_images == BadImagePolicy::FailLog) throw *bad[k];
        spdlog::warn("{}: {}: image left out (images.bad_image: skip)", context.log_id, bad[k]->what());
        skipped_images.add(wanted[k].second.path, bad[k]->problem());
        continue;
      }
      const CameraSetup& setup = setups.decoded(wanted[k].first, sizes[k], decoded[k].size());
      CameraImage image;
      image.camera_index = setup.order;
      image.sequence = casts;
      image.timestamp_ns = wanted[k].second.timestamp_ns;
      image.camera = setup.camera;
      image.city_SE3_ego = shard.city_SE3_ego(image.timestamp_ns);
      image.rgb = std::move(decoded[k]);
      image.mask = setup.mask;
      renderer.add_image(std::move(image));
      ++images_used;
    }
    const auto frame_it = frame_of_sweep.find(si);
    if (frame_it == frame_of_sweep.end()) continue;
    const ShardFrame& frame = *frame_it->second;
    const Eigen::Vector2d ego(frame.city_SE3_ego.tx, frame.city_SE3_ego.ty);
    auto ortho = std::make_shared<const OrthoImage>(renderer.render(ego));
    const std::string sensor_name = sensor_file_name(frame.timestamp_ns, options.output_format);
    const std::string valid_name = fmt::format("{}.valid.png", frame.timestamp_ns);
    // The frame's files are encoded and written while the next casts are made (one frame in
    // flight): with two threads the encode is no serial tail. Nothing it writes is read back.
    encoder.wait();
    encoder.run([&context, &options, &encode_ms, preview = preview_, ortho, sensor_name, valid_name,
                 ts = frame.timestamp_ns] {
      const auto encode_start = std::chrono::steady_clock::now();
      oneapi::tbb::parallel_invoke(
          [&] {
            if (options.output_format == "png")
              image::write_png(context.staging_dir / sensor_name, ortho->rgb);
            else
              image::write_jpeg(context.staging_dir / sensor_name, ortho->rgb, options.jpeg_quality);
          },
          [&] { image::write_png(context.staging_dir / valid_name, ortho->valid, 1); });
      encode_ms += ms_since(encode_start);
      if (preview) write_preview(context, ts, *ortho);
    });
    const double total = static_cast<double>(ortho->rgb.total());
    const auto [ground_fraction, valid_of_ground] =
        ground_coverage(mesh_heights, BevCanvas(ego, spec), ortho->valid);
    coverage_sum += ortho->valid_fraction();
    frames.push_back({{"index", frame.index},
                      {"timestamp_ns", frame.timestamp_ns},
                      {"sensor", sensor_name},
                      {"valid", valid_name},
                      {"casts_so_far", casts},
                      {"warmed_up", casts >= static_cast<std::uint32_t>(shard.settings.warmup_casts)},
                      {"images_in_buffer", renderer.buffered_images()},
                      {"observed_fraction", static_cast<double>(ortho->observed) / total},
                      {"filled_fraction", static_cast<double>(ortho->filled) / total},
                      {"valid_fraction", ortho->valid_fraction()},
                      {"ground_fraction", ground_fraction},
                      {"valid_of_ground_fraction", valid_of_ground}});
    progress.step(fmt::format("{:.1f}% observed, {:.1f}% filled, {:.1f}% of the ground",
                              100.0 * ortho->observed / total, 100.0 * ortho->filled / total,
                              100.0 * valid_of_ground));
  }
  encoder.wait();
  renderer.times().encode_ms += encode_ms;

  const CastStats& cs = renderer.cast_stats();
  const json doc = {{"format", kOrthoFramesFormat},
                    {"log_id", context.log_id},
                    {"mode", to_string(options.mode)},
                    {"output_format", options.output_format},
                    {"canvas",
                     {{"size_px", BevCanvas(Eigen::Vector2d::Zero(), spec).size_px()},
                      {"resolution_m_per_px", spec.resolution_m_per_px},
                      {"half_extent_m", spec.half_extent_m}}},
                    {"casts", casts},
                    {"images_used", images_used},
                    {"images_missing", images_missing},
                    {"images_bad", skipped_images.count()},
                    {"frames", frames}};
  // With the casting range (null = no cut) and the gap filling the frames were made with.
  json written = doc;
  written["max_range_m"] = std::isfinite(options.max_range_m) ? json(options.max_range_m) : json(nullptr);
  written["fill"] = to_string(options.fill);
  write_file_atomic(context.staging_dir / kOrthoFramesFile, written.dump(2) + "\n");

  const double n = std::max<double>(1.0, static_cast<double>(frames.size()));
  const PhaseTimes& t = renderer.times();
  outcome.summary = {{"frames", frames.size()},
                     {"casts", casts},
                     {"images", images_used},
                     {"images_missing", images_missing},
                     {"mode", to_string(options.mode)},
                     {"mean_valid_fraction", coverage_sum / n},
                     {"rays", cs.rays},
                     {"ground_hits", cs.hits}};
  skipped_images.add_to_summary(outcome.summary);
  outcome.summary_line = fmt::format(
      "{} frames from {} casts ({} images), mean coverage {:.1f}%; per frame: decode {:.0f} ms, cast {:.0f} "
      "ms, aggregate {:.0f} ms, fill {:.0f} ms, encode {:.0f} ms",
      frames.size(), casts, images_used, 100.0 * coverage_sum / n, t.decode_ms / n, t.cast_ms / n,
      t.aggregate_ms / n, t.fill_ms / n, t.encode_ms / n);
  return outcome;
}

}  // namespace tbv
