// Map raster cost: ms per 2001^2 raster of the real sample map (skipped when the data is absent)
// and of a synthetic grid of lanes, plus the PNG / JPEG encode time of such a raster.
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>

#include <cmath>
#include <filesystem>
#include <optional>

#include "formats/image_io.h"
#include "map/local_map.h"
#include "render/map_rasterizer.h"
#include "sample_data.h"

namespace tbv {
namespace {

const Eigen::Vector2d kFirstPose(5172.668216028519, 2419.102799750701);

std::optional<std::filesystem::path> real_map_file() {
  const auto data = testing::find_sample_data(TBV_DEFAULT_SAMPLE_DATA);
  if (!data) return std::nullopt;
  const auto dir = *data / "av2_sensor" / testing::kSampleLogId / "map";
  if (!std::filesystem::is_directory(dir)) return std::nullopt;
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    if (entry.path().filename().string().rfind("log_map_archive_", 0) == 0) return entry.path();
  return std::nullopt;
}

// A 40 x 40 m block: 10 parallel lanes of every mark family, a drivable area and 4 crosswalks.
VectorMap synthetic_map(const Eigen::Vector2d& centre) {
  VectorMap map;
  DrivableArea area;
  area.boundary = {{centre.x() - 25, centre.y() - 25, 0},
                   {centre.x() + 25, centre.y() - 25, 0},
                   {centre.x() + 25, centre.y() + 25, 0},
                   {centre.x() - 25, centre.y() + 25, 0}};
  map.drivable_areas.push_back(area);
  for (int i = 0; i < 10; ++i) {
    LaneSegment lane;
    lane.id = i + 1;
    const double y = centre.y() - 18.0 + 3.6 * i;
    for (int k = 0; k <= 20; ++k) {
      const double x = centre.x() - 25.0 + 2.5 * k;
      const double bend = 0.5 * std::sin(0.2 * x);  // gentle curve: many vertices, real offsets
      lane.right_boundary.emplace_back(x, y + bend, 0.0);
      lane.left_boundary.emplace_back(x, y + 3.5 + bend, 0.0);
    }
    lane.right_mark = kAllLaneMarkTypes[static_cast<std::size_t>(2 * i) % kAllLaneMarkTypes.size()];
    lane.left_mark = kAllLaneMarkTypes[static_cast<std::size_t>(2 * i + 1) % kAllLaneMarkTypes.size()];
    lane.is_intersection = i % 3 == 0;
    map.lane_segments.push_back(lane);
  }
  for (int j = 0; j < 4; ++j) {
    PedestrianCrossing crossing;
    crossing.id = 100 + j;
    const double x = centre.x() - 15.0 + 10.0 * j;
    crossing.edge1 = {Eigen::Vector3d(x, centre.y() - 15, 0), Eigen::Vector3d(x, centre.y() + 15, 0)};
    crossing.edge2 = {Eigen::Vector3d(x + 3, centre.y() - 15, 0), Eigen::Vector3d(x + 3, centre.y() + 16, 0)};
    map.pedestrian_crossings.push_back(crossing);
  }
  map.reindex();
  return map;
}

void BM_RasterRealMap(benchmark::State& state) {
  const auto file = real_map_file();
  if (!file) {
    state.SkipWithError("sample data not found (set TBV_SAMPLE_DATA)");
    return;
  }
  const VectorMap map = VectorMap::load_file(*file);
  const LocalMap local = LocalMap::build(map, kFirstPose);
  const BevCanvas canvas(kFirstPose);
  const MapRasterizer rasterizer;
  for (auto _ : state) benchmark::DoNotOptimize(rasterizer.render(local, canvas).data);
}
BENCHMARK(BM_RasterRealMap)->Unit(benchmark::kMillisecond);

void BM_RasterSyntheticMap(benchmark::State& state) {
  const Eigen::Vector2d centre(1000.0, 2000.0);
  const VectorMap map = synthetic_map(centre);
  const BevCanvas canvas(centre);
  const MapRasterizer rasterizer;
  for (auto _ : state) benchmark::DoNotOptimize(rasterizer.render(map, canvas).data);
}
BENCHMARK(BM_RasterSyntheticMap)->Unit(benchmark::kMillisecond);

cv::Mat raster_for_encoding() {
  if (const auto file = real_map_file()) {
    const VectorMap map = VectorMap::load_file(*file);
    return MapRasterizer().render(LocalMap::build(map, kFirstPose), BevCanvas(kFirstPose));
  }
  const Eigen::Vector2d centre(1000.0, 2000.0);
  return MapRasterizer().render(synthetic_map(centre), BevCanvas(centre));
}

void BM_EncodePng(benchmark::State& state) {
  const cv::Mat raster = raster_for_encoding();
  const int level = static_cast<int>(state.range(0));
  std::size_t bytes = 0;
  for (auto _ : state) bytes = image::encode_png(raster, level).size();
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodePng)->Arg(1)->Arg(2)->Arg(3)->Arg(6)->Unit(benchmark::kMillisecond);

// OpenCV with only IMWRITE_PNG_COMPRESSION = 1: zlib level 1 but the default strategy, for
// comparison with encode_png(…, 1) (level 1 + Z_RLE, OpenCV's own no-parameter default).
void BM_EncodePngLevel1DefaultStrategy(benchmark::State& state) {
  const cv::Mat raster = raster_for_encoding();
  std::vector<unsigned char> buffer;
  for (auto _ : state) cv::imencode(".png", raster, buffer, {cv::IMWRITE_PNG_COMPRESSION, 1});
  state.counters["bytes"] = static_cast<double>(buffer.size());
}
BENCHMARK(BM_EncodePngLevel1DefaultStrategy)->Unit(benchmark::kMillisecond);

void BM_EncodeJpeg90(benchmark::State& state) {
  const cv::Mat raster = raster_for_encoding();
  std::size_t bytes = 0;
  for (auto _ : state) bytes = image::encode_jpeg(raster, 90).size();
  state.counters["bytes"] = static_cast<double>(bytes);
}
BENCHMARK(BM_EncodeJpeg90)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace tbv
