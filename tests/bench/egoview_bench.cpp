// Ego-view cost on the real sample log 7fab2350 (map, ground raster, calibration, LiDAR) at its
// first sweep's pose: ms per rendered map (1550 x 2048 front-centre camera) with and without the
// LiDAR occlusion test, and ms per depth map (once per frame, shared by the frame's 7 maps).
// Skipped when the sample data is absent.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <memory>

#include "egoview/depth_map.h"
#include "egoview/egoview_renderer.h"
#include "map/local_map.h"
#include "map/vector_map.h"
#include "real_ego_scene.h"

namespace tbv {
namespace {

struct BenchScene {
  testing::RealEgoScene real;
  LocalMap local;
};

/// The scene, loaded once; null when the sample data is absent.
const BenchScene* bench_scene() {
  static const std::unique_ptr<BenchScene> scene = []() -> std::unique_ptr<BenchScene> {
    const auto data = testing::find_sample_data(TBV_DEFAULT_SAMPLE_DATA);
    if (!data || !std::filesystem::is_directory(*data / "av2_sensor" / testing::kSampleLogId)) return nullptr;
    auto s = std::make_unique<BenchScene>();
    s->real = testing::load_real_ego_scene(*data);
    s->local = LocalMap::build(s->real.map, s->real.city_SE3_ego.translation().head<2>());
    return s;
  }();
  return scene.get();
}

void render_map(benchmark::State& state, bool occlusion) {
  const BenchScene* s = bench_scene();
  if (s == nullptr) {
    state.SkipWithError("sample data absent");
    return;
  }
  const testing::RealEgoScene& r = s->real;
  const EgoViewRenderer renderer;
  const EgoViewScene scene{r.camera, r.city_SE3_ego, &r.ground, occlusion ? &r.depth : nullptr};
  for (auto _ : state) benchmark::DoNotOptimize(renderer.render(s->local, scene).data);
}

void BM_EgoMapRealLogOccluded(benchmark::State& state) {
  render_map(state, true);
}
void BM_EgoMapRealLogUnoccluded(benchmark::State& state) {
  render_map(state, false);
}

void BM_DepthMapRealSweep(benchmark::State& state) {
  const BenchScene* s = bench_scene();
  if (s == nullptr) {
    state.SkipWithError("sample data absent");
    return;
  }
  const testing::RealEgoScene& r = s->real;
  for (auto _ : state)
    benchmark::DoNotOptimize(DepthMap::from_sweep(r.points, SE3(), r.camera).values().data);
}

BENCHMARK(BM_EgoMapRealLogOccluded)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_EgoMapRealLogUnoccluded)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_DepthMapRealSweep)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tbv
