#pragma once
// Geometric accuracy of the orthoimagery, measured against the simulator's ground truth: for
// every frame the orthoimage (OUT/<id>/ortho/<ts>.sensor.jpg + valid.png) is compared with the
// world texture resampled on the same BevCanvas:
//   coverage   share of the window's ground (pixels where the log's raster has a height) that
//              is valid in the orthoimage (observed, or filled within the fill limit);
//              coverage_observed counts directly observed pixels only
//   psnr_db    PSNR over directly observed pixels (RGB, peak 255); psnr_within_25m_db the same
//              within kCornerRangeM of the ego (comparable across casting ranges)
//   offset_px  length of the sub-pixel shift that best aligns output and truth (phase
//              correlation of the luminance, unobserved pixels set to the mean)
//   corner_coverage  the coverage of the crop's ground farther than kCornerRangeM (25 m, the
//              reference's casting range) from the ego, 2-D: the corners of the +-20 m square,
//              which a 25 m range cut never observes
// run_accuracy_main measures the views the run has: the BEV figures above when OUT/<id>/ortho
// holds an ok record, and the ego-view figures of accuracy/ego_accuracy.h under "egoview" (with
// ego_marking_on_paint / ego_corner_offset_px copied to the top level) when OUT/<id>/egoview
// does; "views" lists them, and a run with neither is an error.
// It lives beside the simulator because it needs the truth; no production stage links it.
#include <nlohmann/json.hpp>

#include <filesystem>

#include "render/bev_canvas.h"

namespace tbv {

/// Ground beyond this 2-D distance from the ego counts towards corner_coverage.
inline constexpr double kCornerRangeM = 25.0;

struct FrameAccuracy {
  std::int64_t timestamp_ns = 0;
  double corner_coverage = 0;  // valid / ground pixels farther than kCornerRangeM (1 when none)
  std::size_t corner_ground_px = 0;
  double coverage = 0;           // valid (observed or filled) / pixels where the raster knows the ground
  double coverage_observed = 0;  // directly observed / pixels where the raster knows the ground
  double coverage_window = 0;    // valid / all pixels of the window
  double filled = 0;             // hole-filled pixels / all pixels
  double psnr_db = 0;            // over observed pixels; 0 when none
  double psnr_inner_db = 0;      // over observed pixels within kCornerRangeM of the ego
  double offset_px = 0;          // |(dx, dy)|
  double offset_x_px = 0, offset_y_px = 0;
  bool after_warmup = false;  // the ring buffer held 10 casts by this frame
};

struct AccuracyOptions {
  int warmup_frames = 2;  // frames counted as warm-up in the means marked "after_warmup"
};

/// Measures every frame of the log in `log_dir` (its name is the log id).
/// `out_root`/<log_id>/{ingest,ortho} must exist; `truth_dir` is LOGS_ROOT/<log_id>.truth (its
/// truth.json holds the world texture).
std::vector<FrameAccuracy> measure_ortho_accuracy(const std::filesystem::path& out_root,
                                                  const std::filesystem::path& truth_dir,
                                                  const std::filesystem::path& log_dir,
                                                  const BevCanvasSpec& canvas,
                                                  const AccuracyOptions& options = {});

/// {"log_id", "frames": [...], "mean": {...}, "mean_after_warmup": {...}}.
nlohmann::json accuracy_to_json(const std::string& log_id, const std::vector<FrameAccuracy>& frames,
                                const AccuracyOptions& options);

int run_accuracy_main(int argc, char** argv);

}  // namespace tbv
