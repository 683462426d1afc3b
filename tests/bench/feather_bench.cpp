// Reading the real 100k-point lidar sweep (Feather V2, LZ4_FRAME, two record batches), and writing
// it back. Skips when the shared sample data is absent.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <optional>

#include "core/files.h"
#include "formats/feather.h"
#include "sample_data.h"

namespace {

namespace fs = std::filesystem;

std::optional<fs::path> lidar_sweep() {
  const auto root = tbv::testing::find_sample_data(TBV_DEFAULT_SAMPLE_DATA);
  if (!root) return std::nullopt;
  const fs::path sweep =
      *root / "av2_sensor" / tbv::testing::kSampleLogId / "sensors/lidar/315966265259836000.feather";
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
