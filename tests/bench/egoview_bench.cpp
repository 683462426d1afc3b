// Ego-view cost on the real sample log 7fab2350 (map, ground raster, calibration, LiDAR) at its
// first sweep's pose: ms per rendered map (1550 x 2048 front-centre camera) with and without the
// LiDAR occlusion test, and ms per depth map (once per frame, shared by the frame's 7 maps).
// Skipped when the sample data is absent.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "egoview/depth_map.h"
#include "egoview/egoview_renderer.h"
#include "log/calibration.h"
#include "map/local_map.h"
#include "map/vector_map.h"

namespace tbv {
namespace {

constexpr const char* kLogId = "7fab2350-7eaf-3b7e-a39d-6937a4c1bede";
constexpr std::int64_t kSweepTs = 315966265259836000;

struct RealScene {
  VectorMap map;
  GroundRaster ground;
  PinholeCamera camera;
  SE3 city_SE3_ego;
  std::vector<Eigen::Vector3f> points;  // the sweep, ego frame (image time = sweep time)
  DepthMap depth;
  LocalMap local;
};

/// The scene, loaded once; null when the sample data is absent.
const RealScene* real_scene() {
  static const std::unique_ptr<RealScene> scene = []() -> std::unique_ptr<RealScene> {
    const char* env = std::getenv("TBV_SAMPLE_DATA");
    const std::filesystem::path data =
        env != nullptr ? std::filesystem::path(env) : std::filesystem::path(TBV_SOURCE_DIR) / ".." / "shared" / "data";
    const auto log = data / "av2_sensor" / kLogId;
    if (!std::filesystem::is_directory(log)) return nullptr;
    const std::string id = kLogId;
    auto s = std::make_unique<RealScene>();
    s->map = VectorMap::load_file(log / "map" / ("log_map_archive_" + id + "____PIT_city_47896.json"));
    s->ground = GroundRaster::load(log / "map" / (id + "_ground_height_surface____PIT.npy"),
                                   log / "map" / (id + "___img_Sim2_city.json"));
    const Calibration calibration =
        read_calibration(log / "calibration/egovehicle_SE3_sensor.feather", log / "calibration/intrinsics.feather");
    s->camera = calibration.find_camera("ring_front_center")->camera();
    s->city_SE3_ego = read_pose_table(log / "city_SE3_egovehicle.feather").at(kSweepTs, 0).pose;
    const LidarSweep sweep = read_lidar_sweep(log / "sensors/lidar" / (std::to_string(kSweepTs) + ".feather"));
    for (std::size_t i = 0; i < sweep.size(); ++i) s->points.emplace_back(sweep.x[i], sweep.y[i], sweep.z[i]);
    s->depth = DepthMap::from_sweep(s->points, SE3(), s->camera);
    s->local = LocalMap::build(s->map, s->city_SE3_ego.translation().head<2>());
    return s;
  }();
  return scene.get();
}

void render_map(benchmark::State& state, bool occlusion) {
  const RealScene* s = real_scene();
  if (s == nullptr) {
    state.SkipWithError("sample data absent");
    return;
  }
  const EgoViewRenderer renderer;
  const EgoViewScene scene{s->camera, s->city_SE3_ego, &s->ground, occlusion ? &s->depth : nullptr};
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(s->local, scene).data);
}

void BM_EgoMapRealLogOccluded(benchmark::State& state) { render_map(state, true); }
void BM_EgoMapRealLogUnoccluded(benchmark::State& state) { render_map(state, false); }

void BM_DepthMapRealSweep(benchmark::State& state) {
  const RealScene* s = real_scene();
  if (s == nullptr) {
    state.SkipWithError("sample data absent");
    return;
  }
  for (auto _ : state) benchmark::DoNotOptimize(DepthMap::from_sweep(s->points, SE3(), s->camera).values().data);
}

BENCHMARK(BM_EgoMapRealLogOccluded)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EgoMapRealLogUnoccluded)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthMapRealSweep)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tbv
