#pragma once
// What the per-log stages share beyond core/stage_runner.h: reading the ingest shard with the
// log's vector map and ground raster, the frame's ego position and file names, previews and
// timings. Here, in the lowest wing that every map stage links, so that no stage includes
// another stage's header.
#include <Eigen/Core>
#include <opencv2/core.hpp>

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "core/stage_runner.h"
#include "log/ingest_shard.h"
#include "map/ground_raster.h"
#include "map/local_map.h"
#include "map/vector_map.h"

namespace tbv {

/// What the map stages read: the ingest shard, the log's vector map with its spatial index,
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

/// The log's ground height raster when the shard names one (and its Sim(2)); their digests are
/// appended to `inputs`. Empty when the shard names none.
std::optional<GroundRaster> load_shard_ground_raster(const StageContext& context, const IngestShard& shard,
                                                     std::vector<FileDigest>& inputs);

/// The frame's ego xy in the city frame (the LiDAR-time pose).
Eigen::Vector2d frame_ego_xy(const ShardFrame& frame);
/// "<ts><suffix>", e.g. "315966265259836000.map.png".
std::string frame_file_name(std::int64_t timestamp_ns, std::string_view suffix);
/// An area-averaged square downscale for previews.
cv::Mat downscale(const cv::Mat& image, int size_px);

/// Milliseconds since `start` on the steady clock (the summary lines' per-frame timings).
double ms_since(std::chrono::steady_clock::time_point start);

}  // namespace tbv
