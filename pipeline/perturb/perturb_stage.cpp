#include "perturb/perturb_stage.h"

#include <fmt/format.h>
#include <oneapi/tbb/parallel_for.h>
#include <spdlog/spdlog.h>

#include <chrono>

#include "core/config.h"
#include "core/files.h"
#include "formats/image_io.h"
#include "formats/png_writer.h"
#include "perturb/frame_perturber.h"
#include "render/bev_canvas.h"
#include "render/map_rasterizer.h"
#include "render/stage_support.h"

namespace tbv {
namespace {

using Clock = std::chrono::steady_clock;

/// Per-frame results kept for the reduction (in frame order, so yields do not depend on threads).
struct FrameResult {
  PerturbYields yields;
  double perturb_ms = 0.0;
  double raster_ms = 0.0;  // the positive and the negatives
  double write_ms = 0.0;   // PNG encode + atomic write of the negatives
  int rasters = 0;
  long bands = 0, deflated_bands = 0;  // the negatives' PNG row bands, and those deflated anew
};

}  // namespace

std::string PerturbStage::description() const {
  return "Renders the six synthetic map changes of every frame (<ts>.<change>.map.png + <ts>.<change>.json "
         "sidecar, or a sidecar saying why the change is impossible) and yields.json.";
}

void PerturbStage::add_options(CLI::App& app) {
  app.add_flag("--preview", preview_, "Also write preview/<ts>.contact.png: the positive and each negative");
}

StageOutcome PerturbStage::run(const StageContext& context) {
  const MapStageInputs in = load_map_stage_inputs(context, map_entity_order(context.config));
  const BevCanvasSpec spec = BevCanvasSpec::from_config(context.config);
  const MapRasterizer rasterizer(MapRasterOptions::from_config(context.config));
  const PerturbOptions options = PerturbOptions::from_config(context.config);
  const LocalMapOptions local_options = perturb_local_map_options(spec.half_extent_m, options);
  const std::string config_hash = context.config.hash_of({"perturb"});
  if (preview_) fs::create_directories(context.staging_dir / "preview");

  const auto& frames = in.shard.frames;
  std::vector<FrameResult> results(frames.size());
  oneapi::tbb::parallel_for(std::size_t{0}, frames.size(), [&](std::size_t i) {
    const std::int64_t ts = frames[i].timestamp_ns;
    const Eigen::Vector2d ego = frame_ego_xy(frames[i]);
    const BevCanvas canvas(ego, spec);
    FrameResult& r = results[i];
    auto start = Clock::now();
    const LocalMap base = LocalMap::build(in.map, ego, local_options, &in.index);
    const std::vector<Perturbation> changes = perturb_frame(base, options, context.log_id, ts, config_hash);
    r.perturb_ms = ms_since(start);
    // The positive once, in memory (the stage reads no other stage's rasters); each negative is
    // redrawn only in the rows its change can reach and is byte-identical to a full render.
    start = Clock::now();
    const cv::Mat positive = rasterizer.render(base, canvas);
    r.raster_ms += ms_since(start);
    std::vector<cv::Mat> rasters(changes.size());
    // A negative's PNG re-deflates only the row bands its change reached.
    const png::BandedEncoder encoder(positive, png::EncodeOptions{.level = png::kFlatRasterLevel});
    RowRedrawBuffer negatives(rasterizer, positive);
    for (std::size_t c = 0; c < changes.size(); ++c) {
      const Perturbation& p = changes[c];
      const std::string stem = fmt::format("{}.{}", ts, to_string(p.type));
      write_file_atomic(context.staging_dir / (stem + ".json"),
                        sidecar_json(p, context.log_id, ts, ego).dump(2) + "\n");
      if (!p.ok) continue;
      start = Clock::now();
      const cv::Mat& negative = negatives.draw(p.map, canvas, dirty_rows(p, canvas));
      if (preview_) rasters[c] = negative.clone();
      r.raster_ms += ms_since(start);
      ++r.rasters;
      start = Clock::now();
      int reused = 0;
      write_file_atomic(context.staging_dir / (stem + ".map.png"), encoder.encode(negative, &reused));
      r.bands += encoder.band_count();
      r.deflated_bands += encoder.band_count() - reused;
      r.write_ms += ms_since(start);
    }
    if (preview_) {
      const cv::Mat sheet = contact_sheet(positive, changes, rasters, canvas);
      image::write_png(context.staging_dir / "preview" / frame_file_name(ts, ".contact.png"), sheet, 9);
    }
    r.yields.add_frame(changes);
  });

  PerturbYields yields;
  double perturb_ms = 0.0, raster_ms = 0.0, write_ms = 0.0;
  int rasters = 0;
  long bands = 0, deflated_bands = 0;
  for (const FrameResult& r : results) {
    yields.merge(r.yields);
    perturb_ms += r.perturb_ms;
    raster_ms += r.raster_ms;
    write_ms += r.write_ms;
    rasters += r.rasters;
    bands += r.bands;
    deflated_bands += r.deflated_bands;
  }
  write_file_atomic(context.staging_dir / "yields.json", yields.to_json(context.log_id).dump(2) + "\n");
  spdlog::info("{}: yields over {} frames\n{}", context.log_id, yields.frames(), yields.table());

  StageOutcome outcome;
  outcome.inputs = in.inputs;
  outcome.summary = yields.summary_json();
  const double n = frames.empty() ? 1.0 : static_cast<double>(frames.size());
  outcome.summary_line = fmt::format(
      "{} frames, {} negatives; per frame: {:.1f} ms for the six changes, {:.1f} ms drawing the positive and "
      "the negatives' changed rows, {:.1f} ms encoding and writing the negatives ({:.0f} % of their PNG row "
      "bands deflated, the others the positive's)",
      frames.size(), rasters, perturb_ms / n, raster_ms / n, write_ms / n,
      bands == 0 ? 0.0 : 100.0 * static_cast<double>(deflated_bands) / static_cast<double>(bands));
  return outcome;
}

}  // namespace tbv
