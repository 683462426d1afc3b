// Reading the real 100k-point lidar sweep (Feather V2, LZ4_FRAME, two record batches), and writing
// it back. Skips when the shared sample data is absent.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <optional>

#include "core/files.h"
#include "formats/feather.h"

namespace {

namespace fs = std::filesystem;

std::optional<fs::path> lidar_sweep() {
  fs::path root = fs::path(TBV_SOURCE_DIR) / ".." / "shared" / "data";
  if (const char* env = std::getenv("TBV_SAMPLE_DATA"); env && *env) root = env;
  const fs::path sweep =
      root / "av2_sensor/7fab2350-7eaf-3b7e-a39d-6937a4c1bede/sensors/lidar/315966265259836000.feather";
  if (!fs::is_regular_file(sweep)) return std::nullopt;
  return sweep;
}

void BM_FeatherReadLidarSweep(benchmark::State& state) {
  const auto path = lidar_sweep();
  if (!path) {
    state.SkipWithError("shared sample data not found (set TBV_SAMPLE_DATA)");
    return;
  }
  const std::string bytes = tbv::read_file(*path);
  for (auto _ : state) {
    const auto table = tbv::feather::Table::read_bytes(bytes, path->string());
    benchmark::DoNotOptimize(table.num_rows());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * bytes.size()));
}
BENCHMARK(BM_FeatherReadLidarSweep)->Unit(benchmark::kMillisecond);

void BM_FeatherReadLidarSweepToFloats(benchmark::State& state) {
  const auto path = lidar_sweep();
  if (!path) {
    state.SkipWithError("shared sample data not found (set TBV_SAMPLE_DATA)");
    return;
  }
  const std::string bytes = tbv::read_file(*path);
  for (auto _ : state) {
    const auto table = tbv::feather::Table::read_bytes(bytes, path->string());
    const auto x = table.floats("x");
    const auto y = table.floats("y");
    const auto z = table.floats("z");
    benchmark::DoNotOptimize(x.data());
    benchmark::DoNotOptimize(y.data());
    benchmark::DoNotOptimize(z.data());
  }
}
BENCHMARK(BM_FeatherReadLidarSweepToFloats)->Unit(benchmark::kMillisecond);

void BM_FeatherWriteLidarSweepLz4(benchmark::State& state) {
  const auto path = lidar_sweep();
  if (!path) {
    state.SkipWithError("shared sample data not found (set TBV_SAMPLE_DATA)");
    return;
  }
  const auto table = tbv::feather::Table::read_file(*path);
  for (auto _ : state) benchmark::DoNotOptimize(tbv::feather::write_bytes(table).size());
}
BENCHMARK(BM_FeatherWriteLidarSweepLz4)->Unit(benchmark::kMillisecond);

}  // namespace
