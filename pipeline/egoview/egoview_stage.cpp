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
#include "labels/annotations.h"
#include "labels/frame_labels.h"
#include "log/calibration.h"
#include "perturb/frame_perturber.h"
#include "perturb/perturb_options.h"
#include "render/rasterize_stage.h"

namespace tbv {
namespace {

using nlohmann::json;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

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

StageOutcome EgoViewStage::run(const StageContext& context) {
  const MapStageInputs in = load_map_stage_inputs(context);
  const IngestShard& shard = in.shard;
  const EgoViewOptions options = EgoViewOptions::from_config(context.config);
  const BadImagePolicy bad_images = bad_image_policy(context.config);
  const EgoViewRenderer renderer(options);
  const PerturbOptions perturb_options = PerturbOptions::from_config(context.config);
  const double lane_range = context.config.option<double>("bev.half_extent_m");
  const LocalMapOptions local_options = perturb_local_map_options(lane_range, perturb_options);
  const std::string perturb_hash = context.config.hash_of({"perturb"});

  StageOutcome outcome;
  outcome.inputs = in.inputs;
  GroundRaster ground;
  const bool has_ground = !shard.files.ground_height.empty() && !shard.files.sim2.empty();
  if (has_ground) {
    const fs::path npy = context.log_dir / shard.files.ground_height,
                   sim2 = context.log_dir / shard.files.sim2;
    ground = GroundRaster::load(npy, sim2);
    outcome.inputs.push_back(digest_file(npy, context.log_dir));
    outcome.inputs.push_back(digest_file(sim2, context.log_dir));
  }
  const GroundRaster* ground_ptr = has_ground ? &ground : nullptr;

  AnnotationSet annotations;
  const AnnotatedLog* annotated = nullptr;
  const std::string annotation_path = context.config.option<std::string>("labels.annotations");
  if (!annotation_path.empty()) {
    const fs::path file = fs::absolute(annotation_path);
    annotations = load_annotations(file);
    outcome.inputs.push_back(digest_file(file, file.parent_path()));
    annotated = annotations.find(shard.log_id);
    if (annotated == nullptr)
      spdlog::warn("{}: {}: does not list this log: no real-change labels for it", shard.log_id,
                   file.string());
  }
  const LabelRule rule = label_rule_of(context.config);

  if (preview_) fs::create_directories(context.staging_dir / "preview");
  std::vector<FrameResult> results(shard.frames.size());
  const bool have_camera = shard.cameras_present && shard.calibration.find_camera(options.camera) != nullptr;
  if (have_camera) {
    const PinholeCamera camera = shard.camera(options.camera);
    const cv::Size calibrated_size(camera.width(), camera.height());
    oneapi::tbb::parallel_for(std::size_t{0}, shard.frames.size(), [&](std::size_t i) {
      const ShardFrame& frame = shard.frames[i];
      FrameResult& r = results[i];
      const std::int64_t ts = frame.timestamp_ns;
      r.frame = {{"timestamp_ns", ts}};
      const EgoFrameInputs fin = load_ego_frame(shard, frame, camera, context.log_dir, &r.inputs);
      if (!fin.skip_reason.empty()) {
        r.frame["status"] = "skipped";
        r.frame["reason"] = fin.skip_reason;
        return;
      }
      // The camera image is checked before anything is rendered from it (and before it is copied
      // as <ts>.ego_sensor.jpg): complete data, the calibrated size. Decoded at 1/8 (the whole
      // entropy-coded stream is still read) unless the preview needs it at 1/2.
      const fs::path image_path = context.log_dir / fin.image->path;
      const std::string jpeg = read_file(image_path);
      r.inputs.push_back({fin.image->path, sha256_hex(jpeg), static_cast<std::uint64_t>(jpeg.size())});
      cv::Mat checked;
      try {
        checked =
            image::decode_camera_jpeg(jpeg, image_path.string(), calibrated_size, false, preview_ ? 2 : 8);
      } catch (const Error& e) {
        r.frame["status"] = "skipped";
        r.frame["reason"] = "bad camera image: " + e.problem();
        r.frame["image"] = fin.image->path;
        r.bad_image = e;
        return;
      }
      const EgoViewScene scene{camera, fin.city_SE3_ego_image, ground_ptr, &fin.depth};
      const Eigen::Vector2d ego = fin.city_SE3_ego_image.translation().head<2>();
      const LocalMap base = LocalMap::build(in.map, ego, local_options, &in.index);

      auto start = Clock::now();
      EgoRenderStats stats;
      const EgoRendering positive_rendering = renderer.render_base(base, scene, &stats);
      const cv::Mat& positive = positive_rendering.image;
      r.render_ms += ms_since(start);
      ++r.maps;
      image::write_png(context.staging_dir / frame_file_name(ts, ".ego_map.png"), positive);
      write_file_atomic(context.staging_dir / frame_file_name(ts, ".ego_sensor.jpg"), jpeg);
      if (preview_) write_preview(context.staging_dir, ts, checked, positive);

      json changes = json::object();
      for (const Perturbation& p : perturb_frame(base, perturb_options, context.log_id, ts, perturb_hash)) {
        const std::string stem = fmt::format("{}.{}", ts, to_string(p.type));
        json sidecar = sidecar_json(p, context.log_id, ts, ego);
        json ego_block = {{"camera", camera.name()}, {"camera_timestamp_ns", fin.image->timestamp_ns}};
        Perturbation summary;
        summary.type = p.type;
        summary.ok = p.ok;
        summary.reason = p.reason;
        if (p.ok) {
          const GateResult gate = sample_visibility(changed_geometry(p, base), scene, options);
          ego_block["gate"] = gate.to_json();
          if (gate.visible) {
            start = Clock::now();
            const cv::Mat negative = renderer.render_variant(positive_rendering, p.map, scene);
            r.render_ms += ms_since(start);
            ++r.maps;
            image::write_png(context.staging_dir / (stem + ".ego_map.png"), negative);
          } else {
            summary.ok = false;
            summary.reason = kNotVisible;
          }
        }
        ego_block["status"] = summary.ok ? "ok" : "impossible";
        ego_block["reason"] = summary.ok ? json(nullptr) : json(summary.reason);
        sidecar["egoview"] = ego_block;
        changes[std::string(to_string(p.type))] = summary.ok ? "ok" : summary.reason;
        write_file_atomic(context.staging_dir / (stem + ".json"), sidecar.dump(2) + "\n");
        r.gated.push_back(std::move(summary));
      }
      r.rendered = true;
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
      if (annotated != nullptr)
        r.labels = labels_entry(annotated, shard, frame, fin, camera, scene, options, ground_ptr, rule);
    });
  } else {
    for (std::size_t i = 0; i < shard.frames.size(); ++i)
      results[i].frame = {{"timestamp_ns", shard.frames[i].timestamp_ns},
                          {"status", "skipped"},
                          {"reason", fmt::format("the log has no {} images", options.camera)}};
  }

  // A bad image fails the log (the first by frame order, so the record does not depend on
  // thread timing) or, under images.bad_image: skip, leaves its frame out, counted.
  SkippedImages skipped_images;
  for (const FrameResult& r : results) {
    if (!r.bad_image) continue;
    if (bad_images == BadImagePolicy::FailLog) throw *r.bad_image;
    spdlog::warn("{}: {}: frame left out (images.bad_image: skip)", context.log_id, r.bad_image->what());
    skipped_images.add(r.frame.value("image", std::string()), r.bad_image->problem());
  }

  PerturbYields yields;
  json frames = json::array(), labels = json::array();
  int rendered = 0, maps = 0;
  double render_ms = 0.0;
  for (FrameResult& r : results) {
    frames.push_back(std::move(r.frame));
    if (!r.labels.is_null()) labels.push_back(std::move(r.labels));
    for (FileDigest& d : r.inputs) outcome.inputs.push_back(std::move(d));
    if (!r.rendered) continue;
    yields.add_frame(r.gated);
    ++rendered;
    maps += r.maps;
    render_ms += r.render_ms;
  }
  write_file_atomic(context.staging_dir / "yields.json", yields.to_json(context.log_id).dump(2) + "\n");
  write_file_atomic(context.staging_dir / "frames.json", json{{"format", "tbvgen.egoview_frames/1"},
                                                              {"log_id", context.log_id},
                                                              {"camera", options.camera},
                                                              {"frames", std::move(frames)}}
                                                                 .dump(2) +
                                                             "\n");
  const bool labelled = annotated != nullptr;
  if (labelled)
    write_file_atomic(
        context.staging_dir / "labels.json",
        json{{"format", "tbvgen.egoview_labels/2"}, {"log_id", context.log_id}, {"frames", std::move(labels)}}
                .dump(2) +
            "\n");
  if (rendered > 0)
    spdlog::info("{}: ego-view yields over {} frames\n{}", context.log_id, yields.frames(), yields.table());
  outcome.summary = yields.summary_json();
  outcome.summary["frames_skipped"] = static_cast<int>(shard.frames.size()) - rendered;
  outcome.summary["labels"] = labelled;
  skipped_images.add_to_summary(outcome.summary);
  outcome.summary_line = fmt::format("{} of {} frames rendered, {} ego maps, {:.1f} ms per ego map", rendered,
                                     shard.frames.size(), maps, maps == 0 ? 0.0 : render_ms / maps);
  return outcome;
}

}  // namespace tbv
