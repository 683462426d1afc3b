#include "ortho/groundmesh_stage.h"

#include <spdlog/spdlog.h>

#include "core/error.h"
#include "core/files.h"
#include "map/ground_raster.h"
#include "ortho/ground_mesh.h"

namespace tbv {

namespace {

/// A raw-log path taken from the shard, refused if it could leave the log folder.
fs::path log_file(const StageContext& context, const std::string& relative) {
  const fs::path path(relative);
  bool escapes = path.empty() || path.is_absolute();
  for (const auto& part : path) escapes = escapes || part == "..";
  TBV_CHECK(!escapes, context.log_id, "ingest shard names an unsafe map file '{}'", relative);
  return context.log_dir / path;
}

void add_image_poses(const IngestShard& shard, std::size_t sweep_index,
                     std::vector<Eigen::Vector2d>& points) {
  if (sweep_index >= shard.sweeps.size()) return;  // the shard reader already rejects this
  for (const auto& [camera, image] : shard.sweeps[sweep_index].images) {
    if (!image) continue;
    if (const ShardPose* pose = shard.find_pose(image->timestamp_ns))
      points.emplace_back(pose->city_SE3_ego.tx, pose->city_SE3_ego.ty);
  }
}

nlohmann::json xyz(const Eigen::Vector3d& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

nlohmann::json sidecar(const StageContext& context, const GroundMeshOptions& options,
                       const MeshCentres& centres, const TriangleMesh& mesh, const GroundMeshStats& stats,
                       const DracoEncoding& encoding) {
  const Eigen::AlignedBox3d box = bounding_box(mesh);
  return {{"schema", kGroundMeshSchemaName},
          {"schema_version", kGroundMeshSchemaVersion},
          {"log_id", context.log_id},
          {"mesh_file", kGroundMeshFile},
          {"coordinates", "city"},
          {"cell_m", options.cell_m},
          {"neighbourhood_half_extent_m", options.half_extent_m},
          {"height_interpolation", "bilinear"},
          {"edge", to_string(options.edge)},
          {"order",
           "canonical after ortho::canonical_ground_mesh: vertices row-major over the lattice (y, then x "
           "ascending), cells likewise, per cell T1=(a,b,c), T2=(c,b,d); the raw Draco order is not kept"},
          {"centres", {{"source", centres.source}, {"count", centres.points.size()}}},
          {"cells",
           {{"covered", stats.cells_covered},
            {"kept", stats.cells_kept},
            {"extended", stats.cells_extended},
            {"unknown_height", stats.cells_unknown()}}},
          {"vertices", mesh.vertices.size()},
          {"triangles", mesh.triangles.size()},
          {"bbox", {{"min", xyz(box.min())}, {"max", xyz(box.max())}}},
          {"draco",
           {{"version", draco_version()},
            {"method", to_string(options.draco.method)},
            {"position_quantization_bits", encoding.position_bits},
            {"position_bits_configured", options.draco.position_bits},
            {"encoding_speed", options.draco.encoding_speed},
            {"decoding_speed", options.draco.decoding_speed},
            {"bytes", encoding.bytes.size()}}},
          {"max_roundtrip_error_m", encoding.max_error_m},
          {"max_error_limit_m", options.draco.max_error_m}};
}

}  // namespace

GroundMeshOptions GroundMeshOptions::from_config(const Config& config) {
  GroundMeshOptions options;
  options.cell_m = config.option<double>("groundmesh.cell_m");
  options.half_extent_m = config.option<double>("groundmesh.frame_neighbourhood_m");
  options.edge = parse_mesh_edge(config.option<std::string>("groundmesh.edge"), config.origin());
  options.draco.position_bits = config.option<int>("groundmesh.draco_position_bits");
  options.draco.max_error_m = config.option<double>("groundmesh.max_error_m");
  options.draco.encoding_speed = config.option<int>("groundmesh.draco_encoding_speed");
  options.draco.decoding_speed = config.option<int>("groundmesh.draco_decoding_speed");
  options.draco.method =
      parse_draco_method(config.option<std::string>("groundmesh.draco_method"), config.origin());
  return options;
}

MeshCentres mesh_centres(const IngestShard& shard) {
  MeshCentres centres;
  for (const ShardFrame& frame : shard.frames) {
    centres.points.emplace_back(frame.city_SE3_ego.tx, frame.city_SE3_ego.ty);
    add_image_poses(shard, frame.sweep_index, centres.points);
  }
  for (const ShardCast& cast : shard.warmup_casts) {
    centres.points.push_back(shard.city_SE3_ego(cast.timestamp_ns).translation().head<2>());
    add_image_poses(shard, cast.sweep_index, centres.points);
  }
  centres.source = "casts";
  if (!centres.points.empty()) return centres;
  // A log without camera images has no casts: cover its whole posed trajectory instead, so the
  // mesh still exists for map-only checks and previews.
  for (const ShardSweep& sweep : shard.sweeps)
    if (sweep.pose_available)
      centres.points.push_back(shard.city_SE3_ego(sweep.timestamp_ns).translation().head<2>());
  centres.source = "sweeps";
  TBV_CHECK(!centres.points.empty(), shard.log_id,
            "no frame, warm-up cast or posed sweep to build a mesh around");
  return centres;
}

std::string GroundMeshStage::description() const {
  return "Builds the log's ground mesh: 1 m cells in city coordinates over the +-25 m (l-inf, city axes) "
         "neighbourhood of every frame and warm-up cast, heights interpolated bilinearly from the ground "
         "raster, cells with unknown height dropped; written as a Draco mesh (mesh.drc) checked by decoding, "
         "plus mesh.json.";
}

StageOutcome GroundMeshStage::run(const StageContext& context) {
  const GroundMeshOptions options = GroundMeshOptions::from_config(context.config);
  const IngestShard shard = load_ingest_shard(context.stage_dir("ingest"));
  const fs::path raster_file = log_file(context, shard.files.ground_height);
  const fs::path sim2_file = log_file(context, shard.files.sim2);
  const GroundRaster raster = GroundRaster::load(raster_file, sim2_file);

  const MeshCentres centres = mesh_centres(shard);
  if (centres.source != "casts")
    spdlog::warn("{}: no casts (no camera images): the mesh covers every posed sweep", context.log_id);
  GroundMeshStats stats;
  const TriangleMesh mesh =
      build_ground_mesh(raster, centres.points, options.half_extent_m, options.cell_m, &stats, options.edge);
  TBV_CHECK(!mesh.empty(), context.log_id,
            "no ground height is known within {} m of the trajectory ({} cells)", options.half_extent_m,
            stats.cells_covered);

  const fs::path drc = context.staging_dir / kGroundMeshFile;
  const DracoEncoding encoding = encode_ground_mesh(mesh, options.cell_m, options.draco, drc.string());
  write_file_atomic(drc, encoding.bytes);
  const nlohmann::json json = sidecar(context, options, centres, mesh, stats, encoding);
  write_file_atomic(context.staging_dir / kGroundMeshSidecar, json.dump(2) + "\n");

  StageOutcome outcome;
  outcome.inputs.push_back(digest_file(raster_file, context.log_dir));
  outcome.inputs.push_back(digest_file(sim2_file, context.log_dir));
  outcome.summary = {{"centres", centres.points.size()},
                     {"centre_source", centres.source},
                     {"cells_covered", stats.cells_covered},
                     {"cells_unknown_height", stats.cells_unknown()},
                     {"vertices", mesh.vertices.size()},
                     {"triangles", mesh.triangles.size()},
                     {"bytes", encoding.bytes.size()},
                     {"position_bits", encoding.position_bits},
                     {"max_roundtrip_error_m", encoding.max_error_m}};
  outcome.summary_line = fmt::format(
      "{} triangles, {} vertices, {} B ({} bits), max round-trip error {:.3f} mm", mesh.triangles.size(),
      mesh.vertices.size(), encoding.bytes.size(), encoding.position_bits, encoding.max_error_m * 1000);
  return outcome;
}

}  // namespace tbv
