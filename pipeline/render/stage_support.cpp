#include "render/stage_support.h"

#include <fmt/format.h>
#include <opencv2/imgproc.hpp>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"

namespace tbv {

EntityOrder map_entity_order(const Config& config) {
  return parse_entity_order(config.option<std::string>("rasterize.entity_order"), config.origin());
}

MapStageInputs load_map_stage_inputs(const StageContext& context, EntityOrder order) {
  MapStageInputs in;
  in.shard = load_ingest_shard(context.stage_dir("ingest"));
  TBV_CHECK(!in.shard.files.vector_map.empty(), context.log_id, "the ingest shard names no vector map");
  const fs::path map_path = context.log_dir / in.shard.files.vector_map;
  in.map = VectorMap::load_file(map_path, order);
  in.index = MapIndex(in.map);
  in.inputs.push_back(digest_file(map_path, context.log_dir));
  return in;
}

std::optional<GroundRaster> load_shard_ground_raster(const StageContext& context, const IngestShard& shard,
                                                     std::vector<FileDigest>& inputs) {
  if (shard.files.ground_height.empty() || shard.files.sim2.empty()) return std::nullopt;
  const fs::path npy = context.log_dir / shard.files.ground_height, sim2 = context.log_dir / shard.files.sim2;
  std::optional<GroundRaster> raster = GroundRaster::load(npy, sim2);
  inputs.push_back(digest_file(npy, context.log_dir));
  inputs.push_back(digest_file(sim2, context.log_dir));
  return raster;
}

Eigen::Vector2d frame_ego_xy(const ShardFrame& frame) {
  return {frame.city_SE3_ego.tx, frame.city_SE3_ego.ty};
}

std::string frame_file_name(std::int64_t timestamp_ns, std::string_view suffix) {
  return fmt::format("{}{}", timestamp_ns, suffix);
}

cv::Mat downscale(const cv::Mat& image, int size_px) {
  cv::Mat out;
  cv::resize(image, out, cv::Size(size_px, size_px), 0, 0, cv::INTER_AREA);
  return out;
}

double ms_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace tbv
