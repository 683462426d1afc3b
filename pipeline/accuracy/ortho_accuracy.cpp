#include "accuracy/ortho_accuracy.h"

#include <CLI/CLI.hpp>
#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/manifest.h"
#include "core/stage_outputs.h"
#include "core/stage_runner.h"
#include "core/tool_cli.h"
#include "core/version.h"
#include "formats/image_io.h"
#include "log/ingest_shard.h"
#include "map/ground_raster.h"
#include "accuracy/ego_accuracy.h"
#include "sim/world_texture.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;
using sim::Rgb;
using sim::WorldTexture;

namespace {

WorldTexture load_truth_texture(const fs::path& truth_dir) {
  const fs::path path = truth_dir / "truth.json";
  try {
    const json truth = json::parse(read_file(path));
    return WorldTexture::from_json(truth.at("world_texture"));
  } catch (const json::exception& e) {
    fail(path.string(), "not a simulator truth file: {}", e.what());
  }
}

/// The world texture on the canvas, box-filtered over one pixel's footprint.
cv::Mat truth_image(const WorldTexture& texture, const BevCanvas& canvas) {
  const int n = canvas.size_px();
  cv::Mat image(n, n, CV_8UC3);
  oneapi::tbb::parallel_for(0, n, [&](int row) {
    auto* out = image.ptr<cv::Vec3b>(row);
    for (int col = 0; col < n; ++col) {
      const Eigen::Vector2d city = canvas.pixel_centre_to_city(col, row);
      const Rgb c = texture.color_at(city.x(), city.y(), canvas.resolution());
      for (int k = 0; k < 3; ++k) out[col][k] = cv::saturate_cast<std::uint8_t>(std::lround(c[k]));
    }
  });
  return image;
}

double psnr_over(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  double sum = 0;
  std::size_t count = 0;
  for (int row = 0; row < a.rows; ++row) {
    const auto* pa = a.ptr<cv::Vec3b>(row);
    const auto* pb = b.ptr<cv::Vec3b>(row);
    const auto* pm = mask.ptr<std::uint8_t>(row);
    for (int col = 0; col < a.cols; ++col) {
      if (!pm[col]) continue;
      for (int k = 0; k < 3; ++k) {
        const double d = static_cast<double>(pa[col][k]) - pb[col][k];
        sum += d * d;
      }
      count += 3;
    }
  }
  if (count == 0) return 0;
  const double mse = sum / static_cast<double>(count);
  return mse <= 0 ? 99.0 : 10.0 * std::log10(255.0 * 255.0 / mse);
}

/// Luminance as float with unobserved pixels set to the observed mean (so the mask edge does
/// not dominate the correlation), cropped to an even size.
cv::Mat luminance_for_correlation(const cv::Mat& rgb, const cv::Mat& mask, int size) {
  cv::Mat gray;
  cv::cvtColor(rgb, gray, cv::COLOR_RGB2GRAY);
  gray.convertTo(gray, CV_32F);
  const double mean = cv::mean(gray, mask)[0];
  gray.setTo(mean, mask == 0);
  return gray(cv::Rect(0, 0, size, size)).clone();
}

}  // namespace

std::vector<FrameAccuracy> measure_ortho_accuracy(const fs::path& out_root, const fs::path& truth_dir,
                                                  const fs::path& log_dir, const BevCanvasSpec& spec,
                                                  const AccuracyOptions& options) {
  const std::string log_id = log_dir.filename().string();
  const IngestShard shard = load_ingest_shard(out_root / log_id / "ingest");
  const WorldTexture texture = load_truth_texture(truth_dir);
  // Where the log's raster knows the ground: the only place an orthoimage can be observed.
  const GroundRaster ground =
      GroundRaster::load(log_dir / shard.files.ground_height, log_dir / shard.files.sim2);
  std::vector<FrameAccuracy> results;
  const StageOutputs ortho(out_root / log_id / "ortho");
  for (const ShardFrame& frame : shard.frames) {
    const std::string ts = std::to_string(frame.timestamp_ns);
    const cv::Mat sensor = image::read_image(ortho.frame_file(frame.timestamp_ns, "sensor"));
    const cv::Mat valid = image::read_gray_png(ortho.frame_file(frame.timestamp_ns, "valid"));
    const BevCanvas canvas(Eigen::Vector2d(frame.city_SE3_ego.tx, frame.city_SE3_ego.ty), spec);
    TBV_CHECK(sensor.rows == canvas.size_px() && valid.rows == canvas.size_px(), (ortho.dir() / ts).string(),
              "orthoimage is {} px, the canvas {} px", sensor.rows, canvas.size_px());
    const cv::Mat truth = truth_image(texture, canvas);
    cv::Mat valid_gray = valid;
    if (valid_gray.channels() != 1) cv::cvtColor(valid, valid_gray, cv::COLOR_RGB2GRAY);
    const cv::Mat observed = valid_gray == 255;
    FrameAccuracy acc;
    acc.timestamp_ns = frame.timestamp_ns;
    const double total = static_cast<double>(canvas.size_px()) * canvas.size_px();
    acc.coverage_window = cv::countNonZero(valid_gray) / total;
    acc.filled = cv::countNonZero(valid_gray == 128) / total;
    // Coverage counts valid pixels (observed, or filled from observed neighbours within the
    // fill limit) where the log's raster knows the ground; the directly observed share is
    // reported beside it (forward casting leaves sub-pixel gaps beyond ~7 m, see ortho.md).
    std::size_t ground_pixels = 0, valid_ground = 0, observed_ground = 0, corner_ground = 0, corner_valid = 0;
    const Eigen::Vector2d ego(frame.city_SE3_ego.tx, frame.city_SE3_ego.ty);
    for (int row = 0; row < canvas.size_px(); ++row)
      for (int col = 0; col < canvas.size_px(); ++col) {
        const Eigen::Vector2d city = canvas.pixel_centre_to_city(col, row);
        if (std::isnan(ground.height_at(city.x(), city.y()))) continue;
        ++ground_pixels;
        const std::uint8_t v = valid_gray.at<std::uint8_t>(row, col);
        valid_ground += v != 0;
        observed_ground += v == 255;
        if ((city - ego).norm() > kCornerRangeM) {
          ++corner_ground;
          corner_valid += v != 0;
        }
      }
    acc.coverage = ground_pixels ? static_cast<double>(valid_ground) / ground_pixels : 0.0;
    acc.corner_ground_px = corner_ground;
    acc.corner_coverage = corner_ground ? static_cast<double>(corner_valid) / corner_ground : 1.0;
    acc.coverage_observed = ground_pixels ? static_cast<double>(observed_ground) / ground_pixels : 0.0;
    acc.psnr_db = psnr_over(sensor, truth, observed);
    // The same within kCornerRangeM of the ego: comparable between casting ranges (a longer range
    // adds far, coarser observations to psnr_db's pixel set).
    cv::Mat inner = observed.clone();
    for (int row = 0; row < canvas.size_px(); ++row)
      for (int col = 0; col < canvas.size_px(); ++col)
        if ((canvas.pixel_centre_to_city(col, row) - ego).norm() > kCornerRangeM)
          inner.at<std::uint8_t>(row, col) = 0;
    acc.psnr_inner_db = psnr_over(sensor, truth, inner);
    const int size = canvas.size_px() / 2 * 2;
    cv::Mat window;
    cv::createHanningWindow(window, cv::Size(size, size), CV_32F);
    const cv::Point2d shift = cv::phaseCorrelate(luminance_for_correlation(truth, observed, size),
                                                 luminance_for_correlation(sensor, observed, size), window);
    acc.offset_x_px = shift.x;
    acc.offset_y_px = shift.y;
    acc.offset_px = std::hypot(shift.x, shift.y);
    acc.after_warmup = static_cast<int>(results.size()) >= options.warmup_frames;
    results.push_back(acc);
    spdlog::debug("{} frame {}: coverage {:.1f} % (beyond {} m {:.1f} %), PSNR {:.2f} dB, offset {:.3f} px",
                  log_id, ts, 100 * acc.coverage, kCornerRangeM, 100 * acc.corner_coverage, acc.psnr_db,
                  acc.offset_px);
  }
  return results;
}

json accuracy_to_json(const std::string& log_id, const std::vector<FrameAccuracy>& frames,
                      const AccuracyOptions& options) {
  json out = {{"log_id", log_id}, {"warmup_frames", options.warmup_frames}, {"frames", json::array()}};
  auto mean_of = [&](bool only_after_warmup) {
    double coverage = 0, coverage_observed = 0, psnr = 0, psnr_inner = 0, offset = 0;
    std::size_t corner_ground = 0;
    double corner_valid = 0;
    int n = 0;
    for (const auto& f : frames) {
      if (only_after_warmup && !f.after_warmup) continue;
      coverage += f.coverage;
      corner_ground += f.corner_ground_px;
      corner_valid += f.corner_coverage * static_cast<double>(f.corner_ground_px);
      coverage_observed += f.coverage_observed;
      psnr += f.psnr_db;
      psnr_inner += f.psnr_inner_db;
      offset += f.offset_px;
      ++n;
    }
    if (n == 0) return json(nullptr);
    return json{{"frames", n},
                {"coverage", coverage / n},
                {"coverage_observed", coverage_observed / n},
                // Over all corner ground pixels of the frames (frames without any weigh nothing).
                {"corner_coverage", corner_ground ? corner_valid / static_cast<double>(corner_ground) : 1.0},
                {"corner_ground_px", corner_ground},
                {"psnr_db", psnr / n},
                {"psnr_within_25m_db", psnr_inner / n},
                {"offset_px", offset / n}};
  };
  for (const auto& f : frames)
    out["frames"].push_back({{"timestamp_ns", f.timestamp_ns},
                             {"coverage", f.coverage},
                             {"coverage_observed", f.coverage_observed},
                             {"corner_coverage", f.corner_coverage},
                             {"corner_ground_px", f.corner_ground_px},
                             {"coverage_window", f.coverage_window},
                             {"filled", f.filled},
                             {"psnr_db", f.psnr_db},
                             {"psnr_within_25m_db", f.psnr_inner_db},
                             {"offset_px", f.offset_px},
                             {"offset_x_px", f.offset_x_px},
                             {"offset_y_px", f.offset_y_px},
                             {"after_warmup", f.after_warmup}});
  out["mean"] = mean_of(false);
  out["mean_after_warmup"] = mean_of(true);
  return out;
}

int run_accuracy_main(int argc, char** argv) {
  ToolCli cli(
      {"tbv-accuracy",
       "Measures the views a run made of a simulated log against the simulator's ground truth and "
       "prints one JSON object (\"views\" lists what was measured). BEV, when tbv-ortho completed: "
       "per-frame coverage (valid share of the ground), corner_coverage (the same beyond 25 m from the "
       "ego), PSNR over observed pixels (psnr_db) and registration offset (offset_px, phase "
       "correlation), with their means. Ego view, when tbv-egoview completed: the map's accuracy "
       "(\"egoview\", ego_marking_on_paint, ego_corner_offset_px; see accuracy/ego_accuracy.h). --config "
       "is the config the run used.",
       {"bev", "rasterize", "egoview"},
       /*threads=*/true});
  std::string out_root, truth_dir, log_dir, write_path, unoccluded_out;
  AccuracyOptions options;
  CLI::App& app = cli.app();
  app.add_option("--out", out_root, "Output root of the pipeline run (OUT/<log_id>/ingest, ortho, egoview)")
      ->required();
  app.add_option("--truth", truth_dir, "The log's ground-truth folder LOGS_ROOT/<log_id>.truth")->required();
  app.add_option("--warmup-frames", options.warmup_frames, "Frames excluded from mean_after_warmup");
  app.add_option(
      "--ego-unoccluded-out", unoccluded_out,
      "Output root of a tbv-egoview run with egoview.occlusion=false (ego_occluded_marking_drawn)");
  app.add_option("--write", write_path, "Also write the JSON to this file (atomically)");
  app.add_option("log", log_dir, "The raw log folder (its name is the log id)")->required();
  app.footer(
      "Exit status: 0 on success, 1 when the run or the truth cannot be read, 2 on usage errors, 3 "
      "when --write cannot be written.");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    const Config& config = cli.config();
    fs::path dir = log_dir;
    if (dir.filename().empty()) dir = dir.parent_path();
    const std::string log_id = dir.filename().string();
    // The views the run has: a stage folder with an ok record (a failed or absent stage is not
    // measured; an ego-view-only run needs no ortho stages).
    const auto has_view = [&](const char* stage) {
      const auto record = read_record(fs::path(out_root) / log_id / stage);
      return record && record->ok();
    };
    const bool bev = has_view("ortho"), ego = has_view("egoview");
    TBV_CHECK(bev || ego, (fs::path(out_root) / log_id).string(),
              "neither tbv-ortho nor tbv-egoview has completed for this log: nothing to measure");
    json result = {{"log_id", log_id}, {"views", json::array()}};
    if (bev) {
      const auto frames =
          measure_ortho_accuracy(out_root, truth_dir, dir, BevCanvasSpec::from_config(config), options);
      result.update(accuracy_to_json(log_id, frames, options));
      result["views"].push_back("bev");
    }
    // The ego-view map, when tbv-egoview ran on the log (accuracy/ego_accuracy.h).
    if (ego) {
      result["views"].push_back("egoview");
      result["egoview"] = measure_ego_accuracy(out_root, truth_dir, dir, config, unoccluded_out);
      result["ego_marking_on_paint"] = result["egoview"]["mean"]["marking_on_paint"];
      result["ego_corner_offset_px"] = result["egoview"]["mean"]["corner_offset_px"];
    }
    std::printf("%s\n", result.dump(2).c_str());
    if (!write_path.empty()) write_file_atomic(write_path, result.dump(2) + "\n");
    return kExitOk;
  });
}

}  // namespace tbv
