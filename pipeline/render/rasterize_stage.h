#pragma once
// tbv-rasterize: the unperturbed BEV map raster of every frame (docs/stages/rasterize.md), and
// the labels of real changes when annotations are configured. Also the input loading shared
// with tbv-perturb (which renders its negatives with the same rasterizer on the same canvas).
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/stage_runner.h"
#include "log/ingest_shard.h"
#include "map/local_map.h"
#include "map/vector_map.h"

namespace tbv {

/// What both map stages read: the ingest shard, the log's vector map with its spatial index,
/// and the digest of the map file (for the record's inputs).
struct MapStageInputs {
  IngestShard shard;
  VectorMap map;
  MapIndex index;
  std::vector<FileDigest> inputs;
};
/// Reads OUT/<log_id>/ingest/log.json and the vector map it names (relative to the log folder),
/// its entities in `order` (the BEV map stages pass rasterize.entity_order, map_entity_order).
MapStageInputs load_map_stage_inputs(const StageContext& context, EntityOrder order = EntityOrder::id);
/// rasterize.entity_order: id (default) or file (the reference's drawing order).
EntityOrder map_entity_order(const Config& config);

/// The frame's ego xy in the city frame (the LiDAR-time pose).
Eigen::Vector2d frame_ego_xy(const ShardFrame& frame);
/// "<ts><suffix>", e.g. "315966265259836000.map.png".
std::string frame_file_name(std::int64_t timestamp_ns, std::string_view suffix);
/// An area-averaged square downscale for previews.
cv::Mat downscale(const cv::Mat& image, int size_px);

class RasterizeStage : public Stage {
 public:
  std::string name() const override { return "rasterize"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return {"bev", "rasterize", "labels"}; }
  std::vector<std::string> upstream_stages() const override { return {"ingest"}; }
  bool needed_for(Viewpoint viewpoint) const override { return includes_bev(viewpoint); }
  void add_options(CLI::App& app) override;
  StageOutcome run(const StageContext& context) override;

 private:
  bool preview_ = false;
};

}  // namespace tbv
