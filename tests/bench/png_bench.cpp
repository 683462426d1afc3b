// PNG encoding options measured on real outputs: ms per image and mean bytes for each
// (encoder, layout, filter, level) on the validity masks and the map rasters of a corpus run.
//
//   TBV_BENCH_OUT=<corpus OUT dir> build/bin/tbv_bench_png --benchmark_repetitions=3
//
// reads every OUT/<log>/ortho/*.valid.png ("valid") and OUT/<log>/{rasterize,perturb}/*.map.png
// ("map"); each iteration encodes the next image of the set, so the time is per image. Without
// TBV_BENCH_OUT only the real 7fab2350 map raster (rendered here) is measured. Every option's
// output is decoded once and compared with its input: all of them are lossless.
#include <benchmark/benchmark.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <spng.h>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "formats/image_io.h"
#include "formats/png_writer.h"
#include "map/local_map.h"
#include "render/map_rasterizer.h"
#include "sample_data.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;

// ---- the images ---------------------------------------------------------------------------

std::vector<fs::path> outputs_matching(const fs::path& out, const std::vector<std::string>& stages,
                                       const std::string& suffix) {
  std::vector<fs::path> files;
  if (!fs::is_directory(out)) return files;
  for (const auto& log : fs::directory_iterator(out)) {
    for (const std::string& stage : stages) {
      const fs::path dir = log.path() / stage;
      if (!fs::is_directory(dir)) continue;
      for (const auto& f : fs::directory_iterator(dir)) {
        const std::string name = f.path().filename().string();
        if (name.size() > suffix.size() &&
            name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0)
          files.push_back(f.path());
      }
    }
  }
  std::sort(files.begin(), files.end());
  return files;
}

cv::Mat real_map_raster() {
  const auto data = testing::find_sample_data(TBV_DEFAULT_SAMPLE_DATA);
  if (!data) return {};
  const fs::path dir = *data / "av2_sensor" / testing::kSampleLogId / "map";
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().filename().string().rfind("log_map_archive_", 0) != 0) continue;
    const Eigen::Vector2d pose(5172.668216028519, 2419.102799750701);
    return MapRasterizer().render(LocalMap::build(VectorMap::load_file(entry.path()), pose), BevCanvas(pose));
  }
  return {};
}

// At most 40 images per kind (spread over the set), so a run stays in minutes.
const std::vector<cv::Mat>& images(const std::string& kind) {
  static std::map<std::string, std::vector<cv::Mat>> cache;
  auto [it, fresh] = cache.try_emplace(kind);
  if (!fresh) return it->second;
  const char* out = std::getenv("TBV_BENCH_OUT");
  std::vector<fs::path> files;
  if (out != nullptr) {
    files = kind == "valid" ? outputs_matching(out, {"ortho"}, ".valid.png")
                            : outputs_matching(out, {"rasterize", "perturb"}, ".map.png");
  }
  const std::size_t step = std::max<std::size_t>(1, files.size() / 40);
  for (std::size_t i = 0; i < files.size(); i += step)
    it->second.push_back(kind == "valid" ? image::read_gray_png(files[i]) : image::read_image(files[i]));
  if (it->second.empty() && kind == "map") {
    if (cv::Mat raster = real_map_raster(); !raster.empty()) it->second.push_back(raster);
  }
  return it->second;
}

// ---- the encoders ---------------------------------------------------------------------------

using Encoder = std::function<std::string(const cv::Mat&)>;

std::string opencv_png(const cv::Mat& image, int level, int strategy) {
  cv::Mat bgr;  // as the old encode_png: OpenCV writes BGR input as RGB
  if (image.channels() == 3)
    cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
  else
    bgr = image;
  std::vector<unsigned char> buffer;
  cv::imencode(".png", bgr, buffer, {cv::IMWRITE_PNG_COMPRESSION, level, cv::IMWRITE_PNG_STRATEGY, strategy});
  return std::string(buffer.begin(), buffer.end());
}

std::string spng_png(const cv::Mat& image, int level, int filter_choice, bool palette) {
  spng_ctx* ctx = spng_ctx_new(SPNG_CTX_ENCODER);
  spng_set_option(ctx, SPNG_ENCODE_TO_BUFFER, 1);
  spng_set_option(ctx, SPNG_IMG_COMPRESSION_LEVEL, level);
  spng_set_option(ctx, SPNG_FILTER_CHOICE, filter_choice);
  cv::Mat data = image.isContinuous() ? image : image.clone();
  spng_ihdr ihdr{};
  ihdr.width = static_cast<std::uint32_t>(image.cols);
  ihdr.height = static_cast<std::uint32_t>(image.rows);
  ihdr.bit_depth = 8;
  ihdr.color_type = image.channels() == 1 ? SPNG_COLOR_TYPE_GRAYSCALE : SPNG_COLOR_TYPE_TRUECOLOR;
  std::optional<png::Indexed> indexed = palette ? png::to_palette(image) : std::nullopt;
  if (indexed) ihdr.color_type = SPNG_COLOR_TYPE_INDEXED;
  spng_set_ihdr(ctx, &ihdr);  // before PLTE
  if (indexed) {
    spng_plte plte{};
    plte.n_entries = static_cast<std::uint32_t>(indexed->palette.size());
    for (std::size_t i = 0; i < indexed->palette.size(); ++i)
      plte.entries[i] = {indexed->palette[i][0], indexed->palette[i][1], indexed->palette[i][2], 255};
    spng_set_plte(ctx, &plte);
    data = indexed->indices;
  }
  const std::size_t bytes = data.total() * data.elemSize();
  int status = spng_encode_image(ctx, data.data, bytes, SPNG_FMT_PNG, SPNG_ENCODE_FINALIZE);
  std::size_t size = 0;
  void* buffer = status == 0 ? spng_get_png_buffer(ctx, &size, &status) : nullptr;
  spng_ctx_free(ctx);
  if (buffer == nullptr) fail("spng", "encode failed: {}", spng_strerror(status));
  std::string out(static_cast<const char*>(buffer), size);
  std::free(buffer);
  return out;
}

Encoder ours(int level, png::Filter filter, bool palette) {
  png::EncodeOptions options;
  options.level = level;
  options.filter = filter;
  options.palette = palette;
  return [options](const cv::Mat& image) { return png::encode(image, options); };
}

const std::vector<std::pair<std::string, Encoder>>& encoders() {
  using png::Filter;
  static const std::vector<std::pair<std::string, Encoder>> list = {
      {"opencv_zlib/l1_rle", [](const cv::Mat& m) { return opencv_png(m, 1, cv::IMWRITE_PNG_STRATEGY_RLE); }},
      {"opencv_zlib/l3", [](const cv::Mat& m) { return opencv_png(m, 3, cv::IMWRITE_PNG_STRATEGY_DEFAULT); }},
      {"opencv_zlib/l6", [](const cv::Mat& m) { return opencv_png(m, 6, cv::IMWRITE_PNG_STRATEGY_DEFAULT); }},
      {"spng_zlib/l1_up", [](const cv::Mat& m) { return spng_png(m, 1, SPNG_FILTER_CHOICE_UP, false); }},
      {"spng_zlib/l1_adaptive",
       [](const cv::Mat& m) { return spng_png(m, 1, SPNG_FILTER_CHOICE_ALL, false); }},
      {"spng_zlib/l1_palette",
       [](const cv::Mat& m) { return spng_png(m, 1, SPNG_FILTER_CHOICE_NONE, true); }},
      {"libdeflate/l1_none", ours(1, Filter::None, false)},
      {"libdeflate/l2_none", ours(2, Filter::None, false)},
      {"libdeflate/l4_none", ours(4, Filter::None, false)},
      {"libdeflate/l6_none", ours(6, Filter::None, false)},
      {"libdeflate/l1_sub", ours(1, Filter::Sub, false)},
      {"libdeflate/l1_up", ours(1, Filter::Up, false)},
      {"libdeflate/l1_paeth", ours(1, Filter::Paeth, false)},
      {"libdeflate/l1_adaptive", ours(1, Filter::Adaptive, false)},
      {"libdeflate/l3_up", ours(3, Filter::Up, false)},
      {"libdeflate/l6_up", ours(6, Filter::Up, false)},
      {"libdeflate/l1_palette", ours(1, Filter::None, true)},
      {"libdeflate/l2_palette", ours(2, Filter::None, true)},
      {"libdeflate/l4_palette", ours(4, Filter::None, true)},
      {"libdeflate/l6_palette", ours(6, Filter::None, true)},
      {"libdeflate/l9_palette", ours(9, Filter::None, true)},
  };
  return list;
}

// The most distinct colours of one image of the set (a palette PNG needs <= 256).
int max_colours(const std::string& kind) {
  static std::map<std::string, int> cache;
  auto [it, fresh] = cache.try_emplace(kind, 0);
  if (fresh)
    for (const cv::Mat& image : images(kind)) it->second = std::max(it->second, png::distinct_colours(image));
  return it->second;
}

bool same_pixels(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

void encode_images(benchmark::State& state, const std::string& kind, const Encoder& encode) {
  const std::vector<cv::Mat>& set = images(kind);
  if (set.empty()) {
    state.SkipWithError("no images (set TBV_BENCH_OUT to a corpus OUT dir)");
    return;
  }
  double total_bytes = 0.0;
  for (const cv::Mat& image : set) {
    const std::string bytes = encode(image);
    total_bytes += static_cast<double>(bytes.size());
    const cv::Mat back =
        kind == "valid" ? image::decode_gray_png(bytes, kind) : image::decode_png(bytes, kind);
    if (!same_pixels(image, back)) {
      state.SkipWithError("decoded pixels differ from the input");
      return;
    }
  }
  std::size_t next = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(encode(set[next]).size());
    next = (next + 1) % set.size();
  }
  state.counters["images"] = static_cast<double>(set.size());
  state.counters["KB"] = total_bytes / static_cast<double>(set.size()) / 1000.0;
  state.counters["max_colours"] = max_colours(kind);
}

const bool registered = [] {
  for (const std::string kind : {"valid", "map"})
    for (const auto& [name, encoder] : encoders())
      benchmark::RegisterBenchmark(("png/" + kind + "/" + name).c_str(), [kind, &encoder = encoder](
                                                                             benchmark::State& s) {
        encode_images(s, kind, encoder);
      })->Unit(benchmark::kMillisecond);
  return true;
}();

}  // namespace
}  // namespace tbv
