#include "egoview/egoview_stage.h"

#include <fmt/format.h>
#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <optional>

#include "core/bad_images.h"
#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "egoview/change_gate.h"
#include "formats/camera_image.h"
#include "formats/image_io.h"
#include "formats/png_writer.h"
#include "labels/annotations.h"
#include "labels/frame_labels.h"
#include "log/calibration.h"
#include "perturb/frame_perturber.h"
#include "perturb/perturb_options.h"
#include "render/stage_support.h"

namespace tbv {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

constexpr const char* kNotVisible = "not visible in the ego-view";

struct FrameResult {
  json frame = json::object();
  json labels;                      // null when not labelled
  std::vector<Perturbation> gated;  // type / ok / reason only, for the yields
  bool rendered = false;
  std::vector<FileDigest> inputs;
  double render_ms = 0.0;
  int maps = 0;
  std::optional<Error> bad_image;  // the camera image failed image::decode_camera_jpeg
};

json labels_entry(const AnnotatedLog* log, const IngestShard& shard, const ShardFrame& frame,
                  const EgoFrameInputs& in, const PinholeCamera& camera, const EgoViewScene& scene,
                  const EgoViewOptions& options, const GroundRaster* ground, LabelRule rule) {
  VisibilityOptions reference;
  reference.ground = ground;
  VisibilityOptions occlusion = reference;
  const OcclusionTest test = occlusion_test(scene, options);
  // d_max of §6.3 is per call; here one sample at a time, so the slack uses slack_min_range_m
  // unless the sample is farther (d / max(d, 30 m)).
  occlusion.depth_test = [test](const Eigen::Vector3d& cam, double u, double v) {
    const ImagePoint ip{u, v, cam.z()};
    const long col = std::lround(std::floor(ip.u + 0.5)), row = std::lround(std::floor(ip.v + 0.5));
    return test.visible(cam.z(), cam.norm(), cam.norm(), static_cast<int>(col), static_cast<int>(row));
  };
  const FrameLabel ref = label_frame_ego_view(log, shard.log_id, frame.timestamp_ns, in.city_SE3_ego_image,
                                              camera, {}, reference);
  const FrameLabel occ = label_frame_ego_view(log, shard.log_id, frame.timestamp_ns, in.city_SE3_ego_image,
                                              camera, {}, occlusion);
  // The verdict a sample carries (flattened for tbv-shard, as rasterize's labels.json).
  const RuleLabel& verdict = (options.occlusion_aware_labels ? occ : ref).rule(rule);
  return {{"timestamp_ns", frame.timestamp_ns},
          {"camera_timestamp_ns", in.image->timestamp_ns},
          {"reference", frame_labels_to_json(ref, log)},
          {"occlusion_aware", frame_labels_to_json(occ, log)},
          {"visibility", options.occlusion_aware_labels ? "occlusion_aware" : "reference"},
          {"rule", std::string(label_rule_name(rule))},
          {"is_match", verdict.is_match},
          {"category", std::string(change_category_name(verdict.category))},
          {"class_index", class_index(verdict.map_class)},
          {"class_name", std::string(map_change_class_name(verdict.map_class))}};
}

/// preview/<ts>.jpg at half size (`image`: the camera image decoded at 1/2): camera image | map |
/// blend (image::blend_map_over_image).
/// JPEG, because a preview is for eyes (a third of the PNG's size).
void write_preview(const fs::path& staging_dir, std::int64_t ts, const cv::Mat& image, const cv::Mat& map) {
  cv::Mat small_map;
  cv::resize(map, small_map, image.size(), 0, 0, cv::INTER_AREA);
  cv::Mat strip;
  cv::hconcat(std::vector<cv::Mat>{image, small_map, image::blend_map_over_image(image, small_map)}, strip);
  image::write_jpeg(staging_dir / "preview" / fmt::format("{}.jpg", ts), strip, 90);
}

}  // namespace

EgoFrameInputs load_ego_frame(const IngestShard& shard, const ShardFrame& frame, const PinholeCamera& camera,
                              const fs::path& log_dir, std::vector<FileDigest>* digests) {
  EgoFrameInputs in;
  TBV_CHECK(frame.sweep_index < shard.sweeps.size(), shard.log_id, "frame {} names sweep {} of {}",
            frame.timestamp_ns, frame.sweep_index, shard.sweeps.size());
  const ShardSweep& sweep = shard.sweeps[frame.sweep_index];
  const auto it = sweep.images.find(camera.name());
  if (it == sweep.images.end() || !it->second) {
    in.skip_reason = fmt::format("no {} image within tolerance", camera.name());
    return in;
  }
  in.image = *it->second;
  const ShardPose* image_pose = shard.find_pose(in.image->timestamp_ns);
  if (image_pose == nullptr) {
    in.skip_reason = fmt::format("no pose at the image time {}", in.image->timestamp_ns);
    return in;
  }
  in.city_SE3_ego_image = image_pose->city_SE3_ego.to_se3();
  const SE3 city_SE3_sweep = shard.city_SE3_ego(sweep.timestamp_ns);
  const fs::path sweep_path = log_dir / sweep.path;
  const std::string bytes = read_file(sweep_path);
  if (digests != nullptr)
    digests->push_back({sweep.path, sha256_hex(bytes), static_cast<std::uint64_t>(bytes.size())});
  const LidarSweep lidar = lidar_sweep_from_bytes(bytes, sweep_path.string());
  std::vector<Eigen::Vector3f> points(lidar.size());
  for (std::size_t i = 0; i < lidar.size(); ++i) points[i] = {lidar.x[i], lidar.y[i], lidar.z[i]};
  in.depth = DepthMap::from_sweep(points, in.city_SE3_ego_image.inverse() * city_SE3_sweep, camera);
  if (in.depth.empty()) in.skip_reason = "no LiDAR return projects into the image";
  return in;
}

std::string EgoViewStage::description() const {
  return "Renders the map in the front-centre camera with LiDAR-depth occlusion: <ts>.ego_map.png, the gated "
         "synthetic negatives <ts>.<change>.ego_map.png + sidecars, <ts>.ego_sensor.jpg, yields.json, "
         "frames.json "
         "(and labels.json when labels.annotations lists the log).";
}

void EgoViewStage::add_options(CLI::App& app) {
  app.add_flag("--preview", preview_,
               "Also write preview/<ts>.jpg per frame: camera image | ego map | blend, at half size");
}

namespace {

/// What the stage reads before its first frame: the map, the options of the ego-view and of the
/// changes it gates, the ground raster and the log's annotations. Built in place (not movable):
/// `annotated` points into `annotations`.
struct EgoViewInputs {
  /// Reads the upstream ingest shard and the log's inputs; appends the digests of the files it
  /// reads to `inputs`.
  EgoViewInputs(const StageContext& context, std::vector<FileDigest>& inputs)
      : map(load_map_stage_inputs(context)),
        options(EgoViewOptions::from_config(context.config)),
        bad_images(bad_image_policy(context.config)),
        perturb_options(PerturbOptions::from_config(context.config)),
        local_options(
            perturb_local_map_options(context.config.option<double>("bev.half_extent_m"), perturb_options)),
        perturb_hash(context.config.hash_of({"perturb"})) {
    inputs = map.inputs;
    ground = load_shard_ground_raster(context, map.shard, inputs);
    const std::string annotation_path = context.config.option<std::string>("labels.annotations");
    if (!annotation_path.empty()) {
      const fs::path file = fs::absolute(annotation_path);
      annotations = load_annotations(file);
      inputs.push_back(digest_file(file, file.parent_path()));
      annotated = annotations.find(map.shard.log_id);
      if (annotated == nullptr)
        spdlog::warn("{}: {}: does not list this log: no real-change labels for it", map.shard.log_id,
                     file.string());
    }
    rule = label_rule_of(context.config);
  }
  EgoViewInputs(const EgoViewInputs&) = delete;
  EgoViewInputs& operator=(const EgoViewInputs&) = delete;

  const GroundRaster* ground_raster() const { return ground ? &*ground : nullptr; }

  MapStageInputs map;
  EgoViewOptions options;
  BadImagePolicy bad_images;
  PerturbOptions perturb_options;
  LocalMapOptions local_options;
  std::string perturb_hash;
  std::optional<GroundRaster> ground;
  AnnotationSet annotations;
  const AnnotatedLog* annotated = nullptr;  // this log's annotations, null when not annotated
  LabelRule rule;
};

/// The ego-view of one frame at a time (called from many threads at once: nothing in it changes
/// after construction): the positive, the gated negatives with their sidecars, the copy of the
/// camera image, and the frame's entries of frames.json and labels.json.
class FrameRenderer {
 public:
  FrameRenderer(const StageContext& context, const EgoViewInputs& in, const PinholeCamera& camera,
                bool preview)
      : context_(context), in_(in), camera_(camera), preview_(preview), renderer_(in.options) {}

  /// The frame's files and entries; a frame without its camera image, pose or LiDAR depth is
  /// skipped with the reason, one with a bad camera image is skipped with the error.
  FrameResult render(const ShardFrame& frame) const {
    FrameResult r;
    const std::int64_t ts = frame.timestamp_ns;
    r.frame = {{"timestamp_ns", ts}};
    const EgoFrameInputs fin = load_ego_frame(in_.map.shard, frame, camera_, context_.log_dir, &r.inputs);
    if (!fin.skip_reason.empty()) {
      r.frame["status"] = "skipped";
      r.frame["reason"] = fin.skip_reason;
      return r;
    }
    std::string jpeg;
    cv::Mat checked;
    if (!read_camera_image(*fin.image, jpeg, checked, r)) return r;

    const EgoViewScene scene{camera_, fin.city_SE3_ego_image, in_.ground_raster(), &fin.depth};
    const Eigen::Vector2d ego = fin.city_SE3_ego_image.translation().head<2>();
    const LocalMap base = LocalMap::build(in_.map.map, ego, in_.local_options, &in_.map.index);
    const auto start = Clock::now();
    EgoRenderStats stats;
    const EgoRendering positive = renderer_.render_base(base, scene, &stats);
    r.render_ms += ms_since(start);
    ++r.maps;
    image::write_png(context_.staging_dir / frame_file_name(ts, ".ego_map.png"), positive.image);
    write_file_atomic(context_.staging_dir / frame_file_name(ts, ".ego_sensor.jpg"), jpeg);
    if (preview_) write_preview(context_.staging_dir, ts, checked, positive.image);

    json changes = write_gated_changes(base, positive, scene, *fin.image, ts, ego, r);
    r.rendered = true;
    record_frame(fin, ego, stats, std::move(changes), r);
    if (in_.annotated != nullptr)
      r.labels = labels_entry(in_.annotated, in_.map.shard, frame, fin, camera_, scene, in_.options,
                              in_.ground_raster(), in_.rule);
    return r;
  }

 private:
  /// Reads the camera image and checks it before anything is rendered from it (and before it is
  /// copied as <ts>.ego_sensor.jpg): complete data, the calibrated size. Decoded at 1/8 (the
  /// whole entropy-coded stream is still read) unless the preview needs it at 1/2. False when
  /// the image is bad: the frame is skipped and the image kept for images.bad_image.
  bool read_camera_image(const ShardImage& image, std::string& jpeg, cv::Mat& decoded, FrameResult& r) const {
    const fs::path image_path = context_.log_dir / image.path;
    jpeg = read_file(image_path);
    r.inputs.push_back({image.path, sha256_hex(jpeg), static_cast<std::uint64_t>(jpeg.size())});
    try {
      decoded = image::decode_camera_jpeg(
          jpeg, image_path.string(), cv::Size(camera_.width(), camera_.height()), false, preview_ ? 2 : 8);
    } catch (const Error& e) {
      r.frame["status"] = "skipped";
      r.frame["reason"] = "bad camera image: " + e.problem();
      r.frame["image"] = image.path;
      r.bad_image = e;
      return false;
    }
    return true;
  }

  /// The frame's six changes (tbv-perturb's, from the same seed): each possible one is rendered
  /// only when the ego-view gate sees it, else it becomes impossible ("not visible"). Writes the
  /// negatives and every sidecar; returns frames.json's "changes" (change -> ok or the reason).
  json write_gated_changes(const LocalMap& base, const EgoRendering& positive, const EgoViewScene& scene,
                           const ShardImage& image, std::int64_t ts, const Eigen::Vector2d& ego,
                           FrameResult& r) const {
    json changes = json::object();
    // A negative differs from the positive in the rows its change reaches: its PNG re-deflates
    // only those row bands (made on the first negative; write_png's options).
    std::optional<png::BandedEncoder> encoder;
    for (const Perturbation& p :
         perturb_frame(base, in_.perturb_options, context_.log_id, ts, in_.perturb_hash)) {
      const std::string stem = fmt::format("{}.{}", ts, to_string(p.type));
      json sidecar = sidecar_json(p, context_.log_id, ts, ego);
      json ego_block = {{"camera", camera_.name()}, {"camera_timestamp_ns", image.timestamp_ns}};
      Perturbation summary;
      summary.type = p.type;
      summary.ok = p.ok;
      summary.reason = p.reason;
      if (p.ok) {
        const GateResult gate = sample_visibility(changed_geometry(p, base), scene, in_.options);
        ego_block["gate"] = gate.to_json();
        if (gate.visible) {
          const auto start = Clock::now();
          const cv::Mat negative = renderer_.render_variant(positive, p.map, scene);
          r.render_ms += ms_since(start);
          ++r.maps;
          if (!encoder) encoder.emplace(positive.image, png::EncodeOptions{});
          write_file_atomic(context_.staging_dir / (stem + ".ego_map.png"), encoder->encode(negative));
        } else {
          summary.ok = false;
          summary.reason = kNotVisible;
        }
      }
      ego_block["status"] = summary.ok ? "ok" : "impossible";
      ego_block["reason"] = summary.ok ? json(nullptr) : json(summary.reason);
      sidecar["egoview"] = ego_block;
      changes[std::string(to_string(p.type))] = summary.ok ? "ok" : summary.reason;
      write_file_atomic(context_.staging_dir / (stem + ".json"), sidecar.dump(2) + "\n");
      r.gated.push_back(std::move(summary));
    }
    return changes;
  }

  /// The rendered frame's entry of frames.json.
  static void record_frame(const EgoFrameInputs& fin, const Eigen::Vector2d& ego, const EgoRenderStats& stats,
                           json changes, FrameResult& r) {
    r.frame["status"] = "ok";
    r.frame["camera_timestamp_ns"] = fin.image->timestamp_ns;
    r.frame["camera_dt_ns"] = fin.image->dt_ns;
    r.frame["image"] = fin.image->path;
    r.frame["ego_xy"] = {ego.x(), ego.y()};
    r.frame["depth"] = {{"projected_points", fin.depth.projected_points()},
                        {"splatted_pixels", fin.depth.splatted_pixels()},
                        {"supported_pixels", fin.depth.supported_pixels()}};
    r.frame["positive_pixels"] = {{"drivable_area", stats.drivable_area_px},
                                  {"lane_polygons", stats.lane_polygon_px},
                                  {"lane_boundaries", stats.boundary_px},
                                  {"crosswalks", stats.crosswalk_px}};
    r.frame["changes"] = std::move(changes);
  }

  const StageContext& context_;
  const EgoViewInputs& in_;
  const PinholeCamera camera_;
  const bool preview_;
  const EgoViewRenderer renderer_;
};

/// Every frame's result, in frame order. A log without the configured camera has every frame
/// skipped, with the reason.
std::vector<FrameResult> render_frames(const StageContext& context, const EgoViewInputs& in, bool preview) {
  const IngestShard& shard = in.map.shard;
  std::vector<FrameResult> results(shard.frames.size());
  if (!shard.cameras_present || shard.calibration.find_camera(in.options.camera) == nullptr) {
    for (std::size_t i = 0; i < shard.frames.size(); ++i)
      results[i].frame = {{"timestamp_ns", shard.frames[i].timestamp_ns},
                          {"status", "skipped"},
                          {"reason", fmt::format("the log has no {} images", in.options.camera)}};
    return results;
  }
  const FrameRenderer frame_renderer(context, in, shard.camera(in.options.camera), preview);
  oneapi::tbb::parallel_for(std::size_t{0}, shard.frames.size(),
                            [&](std::size_t i) { results[i] = frame_renderer.render(shard.frames[i]); });
  return results;
}

/// A bad image fails the log (the first by frame order, so the record does not depend on
/// thread timing) or, under images.bad_image: skip, leaves its frame out, counted in `skipped`.
void apply_bad_image_policy(const StageContext& context, BadImagePolicy policy,
                            const std::vector<FrameResult>& results, SkippedImages& skipped) {
  for (const FrameResult& r : results) {
    if (!r.bad_image) continue;
    if (policy == BadImagePolicy::FailLog) throw *r.bad_image;
    spdlog::warn("{}: {}: frame left out (images.bad_image: skip)", context.log_id, r.bad_image->what());
    skipped.add(r.frame.value("image", std::string()), r.bad_image->problem());
  }
}

/// The frames' results merged in frame order.
struct EgoViewTotals {
  PerturbYields yields;
  json frames = json::array(), labels = json::array();
  int rendered = 0, maps = 0;
  double render_ms = 0.0;
};

/// Merges the results (their input digests into `inputs`, in frame order).
EgoViewTotals merge_frames(std::vector<FrameResult>& results, std::vector<FileDigest>& inputs) {
  EgoViewTotals totals;
  for (FrameResult& r : results) {
    totals.frames.push_back(std::move(r.frame));
    if (!r.labels.is_null()) totals.labels.push_back(std::move(r.labels));
    for (FileDigest& d : r.inputs) inputs.push_back(std::move(d));
    if (!r.rendered) continue;
    totals.yields.add_frame(r.gated);
    ++totals.rendered;
    totals.maps += r.maps;
    totals.render_ms += r.render_ms;
  }
  return totals;
}

/// yields.json, frames.json and, when the log is annotated, labels.json.
void write_log_files(const StageContext& context, const EgoViewInputs& in, EgoViewTotals& totals) {
  write_file_atomic(context.staging_dir / "yields.json",
                    totals.yields.to_json(context.log_id).dump(2) + "\n");
  write_file_atomic(context.staging_dir / "frames.json", json{{"format", "tbvgen.egoview_frames/1"},
                                                              {"log_id", context.log_id},
                                                              {"camera", in.options.camera},
                                                              {"frames", std::move(totals.frames)}}
                                                                 .dump(2) +
                                                             "\n");
  if (in.annotated != nullptr)
    write_file_atomic(context.staging_dir / "labels.json", json{{"format", "tbvgen.egoview_labels/2"},
                                                                {"log_id", context.log_id},
                                                                {"frames", std::move(totals.labels)}}
                                                                   .dump(2) +
                                                               "\n");
}

/// The record's summary (the yields, skipped frames and images) and the summary line.
void summarise(const StageContext& context, const EgoViewInputs& in, const EgoViewTotals& totals,
               const SkippedImages& skipped_images, StageOutcome& outcome) {
  const std::size_t frames = in.map.shard.frames.size();
  if (totals.rendered > 0)
    spdlog::info("{}: ego-view yields over {} frames\n{}", context.log_id, totals.yields.frames(),
                 totals.yields.table());
  outcome.summary = totals.yields.summary_json();
  outcome.summary["frames_skipped"] = static_cast<int>(frames) - totals.rendered;
  outcome.summary["labels"] = in.annotated != nullptr;
  skipped_images.add_to_summary(outcome.summary);
  outcome.summary_line =
      fmt::format("{} of {} frames rendered, {} ego maps, {:.1f} ms per ego map", totals.rendered, frames,
                  totals.maps, totals.maps == 0 ? 0.0 : totals.render_ms / totals.maps);
}

}  // namespace

StageOutcome EgoViewStage::run(const StageContext& context) {
  StageOutcome outcome;
  const EgoViewInputs in(context, outcome.inputs);
  if (preview_) fs::create_directories(context.staging_dir / "preview");
  std::vector<FrameResult> results = render_frames(context, in, preview_);
  SkippedImages skipped_images;
  apply_bad_image_policy(context, in.bad_images, results, skipped_images);
  EgoViewTotals totals = merge_frames(results, outcome.inputs);
  write_log_files(context, in, totals);
  summarise(context, in, totals, skipped_images, outcome);
  return outcome;
}

}  // namespace tbv
