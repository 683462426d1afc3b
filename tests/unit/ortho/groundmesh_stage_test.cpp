#include "ortho/groundmesh_stage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/files.h"
#include "core/manifest.h"
#include "log/ingest_stage.h"
#include "map/ground_raster.h"
#include "ortho/ground_mesh.h"
#include "test_support.h"

namespace tbv {
namespace {

std::string test_config() {
  return (testing::source_dir() / "configs" / "test.yaml").string();
}

// Ingest + groundmesh on the real sample log (poses and map, no camera images).
TEST(GroundMeshStage, RealSampleLogEndToEnd) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const fs::path log = data / "av2_sensor" / testing::kSampleLogId;
  testing::ScratchDir dir;
  const std::string out = (dir / "out").string();
  IngestStage ingest;
  ASSERT_EQ(testing::run_stage(ingest, {"--config", test_config(), "--out", out, "-q", log.string()}), 0);
  GroundMeshStage stage;
  ASSERT_EQ(testing::run_stage(
                stage, {"--config", test_config(), "--out", out, "-q", "--threads", "2", log.string()}),
            0);

  const fs::path stage_dir = dir / "out" / testing::kSampleLogId / "groundmesh";
  const auto record = read_record(stage_dir);
  ASSERT_TRUE(record && record->ok()) << (record ? record->error : "no record");
  ASSERT_EQ(record->outputs.size(), 2u);
  EXPECT_EQ(record->outputs[0].path, "mesh.drc");
  EXPECT_EQ(record->outputs[1].path, "mesh.json");
  EXPECT_EQ(record->inputs[0].path, "ingest/record.json");

  const nlohmann::json json = nlohmann::json::parse(read_file(stage_dir / "mesh.json"));
  EXPECT_EQ(json.at("schema"), "tbvgen.groundmesh.mesh");
  EXPECT_EQ(json.at("coordinates"), "city");
  EXPECT_EQ(json.at("draco").at("method"), "edgebreaker");
  EXPECT_EQ(json.at("draco").at("bytes").get<std::uint64_t>(), fs::file_size(stage_dir / "mesh.drc"));
  EXPECT_LT(json.at("max_roundtrip_error_m").get<double>(), 0.005);

  // The file decodes into exactly what mesh.json describes, in canonical order.
  const TriangleMesh mesh = load_ground_mesh(stage_dir / "mesh.drc", 1.0);
  EXPECT_EQ(mesh.triangles.size(), json.at("triangles").get<std::size_t>());
  EXPECT_EQ(mesh.vertices.size(), json.at("vertices").get<std::size_t>());
  EXPECT_EQ(mesh.triangles.size(), 2 * json.at("cells").at("kept").get<std::size_t>());
  // Two sweeps 0.1 s apart: one frame, no warm-up cast, so one 51 x 51 square.
  const IngestShard shard = load_ingest_shard(dir / "out" / testing::kSampleLogId / "ingest");
  ASSERT_EQ(shard.frames.size(), 1u);
  EXPECT_EQ(json.at("centres").at("count"), 1);
  EXPECT_EQ(json.at("cells").at("covered"), 51 * 51);
  EXPECT_GT(mesh.triangles.size(), 3000u);
  const auto map_dir = log / "map";
  const std::string id = testing::kSampleLogId;
  const GroundRaster raster = GroundRaster::load(map_dir / (id + "_ground_height_surface____PIT.npy"),
                                                 map_dir / (id + "___img_Sim2_city.json"));
  // Known corners carry the bilinear height; the corners past the known ground's edge
  // (groundmesh.edge: extend) a height within the raster's range, and only they are unknown.
  std::size_t edge_vertices = 0;
  for (const Eigen::Vector3d& v : mesh.vertices) {
    const double x = std::round(v.x()), y = std::round(v.y());
    EXPECT_NEAR(v.x(), x, 0.005);
    const double bilinear = raster.height_bilinear(x, y);
    if (std::isnan(bilinear)) {
      // The mean of the known cells within 1.15 m: between the lowest and highest of them.
      ++edge_vertices;
      double low = std::numeric_limits<double>::infinity(), high = -low;
      for (double dx = -1.2; dx <= 1.2; dx += 0.05)
        for (double dy = -1.2; dy <= 1.2; dy += 0.05) {
          const double h = raster.height_at(x + dx, y + dy);
          if (std::isfinite(h)) low = std::min(low, h), high = std::max(high, h);
        }
      EXPECT_GE(v.z(), low - 1e-3);
      EXPECT_LE(v.z(), high + 1e-3);
    } else {
      EXPECT_NEAR(v.z(), bilinear, 0.005);
    }
  }
  EXPECT_EQ(json.at("edge"), "extend");
  EXPECT_GT(json.at("cells").at("extended").get<std::size_t>(), 0u);
  EXPECT_GT(edge_vertices, 0u);
  // Under the frame's ego: the mesh agrees with the raster's own lookup (0.3 m cells, float16
  // heights), and the ego origin sits ~0.32 m above the ground (docs/log-format.md §5.3).
  const QuatPose& ego = shard.frames[0].city_SE3_ego;
  const double ground = GroundMeshHeights(mesh, 1.0).height_at(ego.tx, ego.ty);
  EXPECT_NEAR(ground, raster.height_at(ego.tx, ego.ty), 0.15);
  EXPECT_NEAR(ego.tz - ground, 0.32, 0.1);

  // Same inputs, another thread count: byte-identical outputs.
  const std::string drc = read_file(stage_dir / "mesh.drc");
  const std::string sidecar = read_file(stage_dir / "mesh.json");
  ASSERT_EQ(testing::run_stage(
                stage, {"--config", test_config(), "--out", out, "-q", "--threads", "1", log.string()}),
            0);
  EXPECT_EQ(read_file(stage_dir / "mesh.drc"), drc);
  EXPECT_EQ(read_file(stage_dir / "mesh.json"), sidecar);
}

TEST(GroundMeshStage, FailsWithoutIngest) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const fs::path log = data / "av2_sensor" / testing::kSampleLogId;
  testing::ScratchDir dir;
  GroundMeshStage stage;
  EXPECT_EQ(testing::run_stage(
                stage, {"--config", test_config(), "--out", (dir / "out").string(), "-q", log.string()}),
            1);
  const auto record = read_record(dir / "out" / testing::kSampleLogId / "groundmesh");
  ASSERT_TRUE(record);
  EXPECT_EQ(record->status, "failed");
  EXPECT_NE(record->error.find("ingest"), std::string::npos) << record->error;
}

TEST(GroundMeshStage, OptionsComeFromTheGroundmeshSection) {
  Config config = Config::load_file(test_config());
  const GroundMeshOptions options = GroundMeshOptions::from_config(config);
  EXPECT_EQ(options.cell_m, 1.0);
  EXPECT_EQ(options.half_extent_m, 25.0);
  EXPECT_EQ(options.draco.max_error_m, 0.005);
  EXPECT_EQ(options.draco.method, DracoMethod::edgebreaker);
  config.set("groundmesh.draco_position_bits", 40);
  EXPECT_THROW(GroundMeshOptions::from_config(config), Error);
  config.set("groundmesh.draco_position_bits", 0);
  config.set("groundmesh.draco_method", "zip");
  EXPECT_THROW(GroundMeshOptions::from_config(config), Error);
}

}  // namespace
}  // namespace tbv

namespace tbv {
namespace {

ShardPose pose_at(std::int64_t ts, double x, double y) {
  ShardPose pose;
  pose.timestamp_ns = ts;
  pose.city_SE3_ego.tx = x;
  pose.city_SE3_ego.ty = y;
  return pose;
}

TEST(MeshCentres, FramesCastsAndTheirImagePoses) {
  IngestShard shard;
  shard.log_id = "synthetic";
  shard.poses = {pose_at(100, 1, 2), pose_at(110, 1.5, 2), pose_at(200, 10, 20), pose_at(300, 30, 40)};
  shard.sweeps.resize(3);
  shard.sweeps[0].timestamp_ns = 100;
  shard.sweeps[0].images["ring_front_center"] = ShardImage{110, 10, "img.jpg"};
  shard.sweeps[0].images["ring_rear_left"] = std::nullopt;  // no image within tolerance
  shard.sweeps[1].timestamp_ns = 200;
  shard.sweeps[2].timestamp_ns = 300;
  shard.frames.push_back(ShardFrame{0, 100, 0, shard.poses[0].city_SE3_ego});
  shard.warmup_casts.push_back(ShardCast{200, 1});
  const MeshCentres centres = mesh_centres(shard);
  EXPECT_EQ(centres.source, "casts");
  ASSERT_EQ(centres.points.size(), 3u);  // the sweep 300 is neither frame nor cast
  EXPECT_EQ(centres.points[0], Eigen::Vector2d(1, 2));
  EXPECT_EQ(centres.points[1], Eigen::Vector2d(1.5, 2));  // the image's own pose
  EXPECT_EQ(centres.points[2], Eigen::Vector2d(10, 20));

  // No casts at all (map-only log): every posed sweep.
  shard.frames.clear();
  shard.warmup_casts.clear();
  for (auto& sweep : shard.sweeps) sweep.pose_available = true;
  shard.sweeps[1].pose_available = false;
  const MeshCentres fallback = mesh_centres(shard);
  EXPECT_EQ(fallback.source, "sweeps");
  EXPECT_EQ(fallback.points, (std::vector<Eigen::Vector2d>{{1, 2}, {30, 40}}));
  for (auto& sweep : shard.sweeps) sweep.pose_available = false;
  EXPECT_THROW(mesh_centres(shard), Error);
}

}  // namespace
}  // namespace tbv
