#include "render/rasterize_stage.h"

#include <fmt/format.h>
#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <chrono>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "formats/image_io.h"
#include "formats/png_writer.h"
#include "labels/annotations.h"
#include "labels/frame_labels.h"
#include "render/bev_canvas.h"
#include "render/map_rasterizer.h"
#include "render/stage_support.h"

namespace tbv {
namespace {

using nlohmann::json;

constexpr int kPreviewPx = 400;

/// labels.json: every frame's label under both rules, with the configured rule's verdict
/// flattened into is_match / category / class_index / class_name for the shard stage.
json labels_json(const AnnotatedLog& log, const IngestShard& shard, LabelRule rule) {
  json frames = json::array();
  for (const ShardFrame& frame : shard.frames) {
    const FrameLabel label = label_frame(&log, shard.log_id, frame.timestamp_ns, frame_ego_xy(frame));
    json entry = frame_labels_to_json(label, &log);
    const RuleLabel& verdict = label.rule(rule);
    entry["is_match"] = verdict.is_match;
    entry["category"] = std::string(change_category_name(verdict.category));
    entry["class_index"] = class_index(verdict.map_class);
    entry["class_name"] = std::string(map_change_class_name(verdict.map_class));
    frames.push_back(std::move(entry));
  }
  return {{"format", "tbvgen.labels/2"},
          {"log_id", shard.log_id},
          {"rule", std::string(label_rule_name(rule))},
          {"frames", std::move(frames)}};
}

/// Writes labels.json when labels.annotations names a file that has this log; returns whether
/// it did, and adds the annotation file to the inputs.
bool write_labels(const StageContext& context, const IngestShard& shard, StageOutcome& outcome) {
  const std::string path = context.config.option<std::string>("labels.annotations");
  if (path.empty()) return false;
  const fs::path file = fs::absolute(path);
  const AnnotationSet set = load_annotations(file);
  outcome.inputs.push_back(digest_file(file, file.parent_path()));
  const AnnotatedLog* log = set.find(shard.log_id);
  if (log == nullptr) {
    spdlog::warn("{}: {}: does not list this log: no real-change labels for it", shard.log_id, file.string());
    return false;
  }
  const json out = labels_json(*log, shard, label_rule_of(context.config));
  write_file_atomic(context.staging_dir / "labels.json", out.dump(2) + "\n");
  return true;
}

}  // namespace

std::string RasterizeStage::description() const {
  return "Renders the unperturbed BEV map raster <ts>.map.png of every frame (and labels.json of real "
         "changes "
         "when labels.annotations is set).";
}

void RasterizeStage::add_options(CLI::App& app) {
  app.add_flag("--preview", preview_, "Also write preview/<ts>.map.png (400 px) per frame");
}

StageOutcome RasterizeStage::run(const StageContext& context) {
  const MapStageInputs in = load_map_stage_inputs(context, map_entity_order(context.config));
  const BevCanvasSpec spec = BevCanvasSpec::from_config(context.config);
  const MapRasterizer rasterizer(MapRasterOptions::from_config(context.config));
  LocalMapOptions local_options;
  local_options.lane_range_m = spec.half_extent_m;
  if (preview_) fs::create_directories(context.staging_dir / "preview");

  const auto& frames = in.shard.frames;
  std::vector<double> ms(frames.size(), 0.0);
  oneapi::tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t i) {
    const auto start = std::chrono::steady_clock::now();
    const Eigen::Vector2d ego = frame_ego_xy(frames[i]);
    const LocalMap local = LocalMap::build(in.map, ego, local_options, &in.index);
    const cv::Mat raster = rasterizer.render(local, BevCanvas(ego, spec));
    ms[i] = ms_since(start);
    image::write_png(context.staging_dir / frame_file_name(frames[i].timestamp_ns, ".map.png"), raster,
                     png::kFlatRasterLevel);
    if (preview_)
      image::write_png(context.staging_dir / "preview" / frame_file_name(frames[i].timestamp_ns, ".map.png"),
                       downscale(raster, kPreviewPx), 9);
  });

  StageOutcome outcome;
  outcome.inputs = in.inputs;
  const bool labelled = write_labels(context, in.shard, outcome);
  double total_ms = 0.0;
  for (double m : ms) total_ms += m;
  const double mean_ms = frames.empty() ? 0.0 : total_ms / static_cast<double>(frames.size());
  outcome.summary = {{"frames", frames.size()},
                     {"labels", labelled},
                     {"window", spec.centre_rule == CentreRule::Snapped ? "snapped" : "reference_truncated"},
                     {"entity_order", to_string(map_entity_order(context.config))}};
  outcome.summary_line = fmt::format("{} frames, {:.1f} ms per raster{}", frames.size(), mean_ms,
                                     labelled ? ", labels.json written" : "");
  return outcome;
}

}  // namespace tbv
