#pragma once
// Accuracy of the ego-view map (tbv-egoview, docs/stages/egoview.md) against the simulator's
// ground truth. Every figure is decided by the TRUTH, never by the image's luminance and never
// by the stage's own projection code:
//
// The truth ray of pixel (i, j) is the ray the simulated camera cast for that pixel: the truth
// camera (truth.json "cameras") at the true pose at the camera timestamp (the log's
// city_SE3_egovehicle.feather, which the simulator writes exactly from its trajectory), through
// K coordinates (i, j) (camera_simulator.h, geometry/pinhole_camera.h), onto the true scene
// (the 0.3 m true ground grid rebuilt from truth.json + the parked-car boxes, sim_scene.h).
// Pixel (i, j) is centred at K coordinate (i, j), as everywhere in the project.
//
//   marking_on_paint   among rendered marking pixels of <ts>.ego_map.png (painted-line colours
//       white / yellow / blue and crosswalk gray / white of the ego palette; red = NONE/UNKNOWN
//       boundaries is not paint and is left out) whose truth ray reaches the ground within
//       max_range_m (30 m) without hitting a box, the share whose ground point is paint of the
//       same kind: yellow / blue on a painted line (within the stroke's half width of its
//       polyline, or on a stop line), gray inside a world crosswalk, white on either (white is
//       both a line and a crosswalk colour). Dashed lines count over their whole length (the map
//       carries no dash phase; the TbV convention draws 1 m / 2 m dashes, the world 3 m / 9 m) and
//       a crosswalk is its whole quad (the world paints bars, the map convention fills stripes):
//       the figure measures registration, not paint conventions. Ground points in a true
//       real-change region (truth.json "changes": the world was edited away from the map, so the
//       rendering rightly shows the stale map there) are left out and counted as
//       marking_in_real_change_px. No tolerance: the decision is
//       at the pixel centre, where both renderers sample. Reported beside it: the share that is
//       paint at the centre with dashes and bars as painted (paint_coverage > 0), and the share
//       whose pixel footprint (3 x 3 sub-pixel rays) touches same-kind paint.
//   over_obstacle_px   rendered marking pixels whose truth ray hits a box (within 30 m).
//   occluded_marking_drawn   among the pixels whose truth ray hits a parked car within 30 m
//       and where the map has a marking that a rendering without occlusion would draw, hidden
//       behind the car by more than the largest slack of the test (slack_m * range /
//       slack_min_range_m: nearer, §6.3 draws it on purpose), the share
//       where the rendering still draws a marking colour; occluded_hidden_px counts the correctly
//       hidden ones (the figure is vacuous when it is 0). "Would be drawn": with
//       unoccluded_out_root, the same frame rendered by tbv-egoview with egoview.occlusion=false
//       has a marking colour there (exact); without it, the ray continued behind the car reaches
//       within 30 m a SOLID world line or a world crosswalk (whose rendered and painted
//       footprints coincide; a lower bound, the local map's range is not known here).
//   corner_offset_px   per world crosswalk corner (the crossing quad of the log map, kept only
//       when its bars in the truth texture are exactly crosswalk_bars() of those edges) within
//       30 m, in the image and unoccluded (the truth ray through its pixel hits the ground within
//       0.5 m of it): the imaged corner is the projection of the corner's true 3-D point (height
//       from the true ground) by the truth camera. The rendered corner is found from the rendered
//       output only: the rendered crosswalk mask (gray or white pixels) in a window around the
//       imaged corner is aligned against the truth crosswalk mask (truth ray inside the world
//       quad) by align_masks(); the offset is the length of the best shift. Pixels whose truth
//       ray hits a box or the sky, or that lie near a world painted line outside the quad (whose
//       white the rendered mask cannot tell from crosswalk white), do not count in the alignment.
// It lives beside the simulator because it needs the truth; no production stage links it.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace tbv {

class Config;

struct EgoAccuracyOptions {
  std::string camera = "ring_front_center";  // egoview.camera of the config
  double max_range_m = 30.0;                 // marking pixels / corners farther are not measured
  int corner_window_px = 64;                 // side of the truth window around an imaged corner
  int corner_search_px = 12;                 // largest shift tried in each axis
  double corner_blur_px = 1.5;               // Gaussian sigma applied to both masks before aligning
  // Output root of a tbv-egoview run on the same log with egoview.occlusion=false: then a pixel
  // "would be drawn without occlusion" when that rendering draws a marking there (empty: the
  // truth decides, see occluded_marking_drawn above).
  std::filesystem::path unoccluded_out_root;
  // egoview.slack_m / egoview.slack_min_range_m of the run: an occluded pixel counts only when the
  // ground behind the car is farther than the car by more than the largest slack the occlusion
  // test can grant there (slack_m * range / slack_min_range_m) — nearer than that, drawing it is
  // the method (docs/method.md §6.3), not an error.
  double slack_m = 3.0;
  double slack_min_range_m = 30.0;
};

/// The shift s that best aligns a rendered mask with a truth mask: rendered(p + s) ~ truth(p),
/// minimising the mean over `care` pixels of squared differences of the Gaussian-blurred masks
/// (sigma blur_px): integer search over [-search_px, search_px]^2, then a bilinear 0.05 px
/// search within +-1 px of the best integer shift.
/// `truth` and `care` are N x N (CV_8U, non-zero = inside / counted); `rendered` is the same
/// window grown by search_px on every side ((N + 2 search_px)^2, CV_8U), so that the window
/// pixel p corresponds to rendered pixel p + (search_px, search_px).
/// Defined inline here so that the sim unit tests (linked to tbv_sim only) can test it.
struct MaskShift {
  bool ok = false;  // false: no care pixel, or the minimum is on the search border
  double dx = 0, dy = 0;
  double cost = 0;  // mean squared difference at the optimum
};

namespace ego_accuracy_detail {

/// Mean squared difference over `care` with `rendered` sampled at window pixel p + (ox, oy).
inline double masked_cost(const cv::Mat& rendered, const cv::Mat& truth, const cv::Mat& care, double ox,
                          double oy) {
  const cv::Mat m = (cv::Mat_<double>(2, 3) << 1, 0, ox, 0, 1, oy);
  cv::Mat shifted;
  cv::warpAffine(rendered, shifted, m, truth.size(), cv::INTER_LINEAR | cv::WARP_INVERSE_MAP,
                 cv::BORDER_REPLICATE);
  double sum = 0;
  int n = 0;
  for (int row = 0; row < truth.rows; ++row) {
    const auto* r = shifted.ptr<float>(row);
    const auto* t = truth.ptr<float>(row);
    const auto* c = care.ptr<std::uint8_t>(row);
    for (int col = 0; col < truth.cols; ++col) {
      if (!c[col]) continue;
      const double d = static_cast<double>(r[col]) - t[col];
      sum += d * d;
      ++n;
    }
  }
  return n == 0 ? 0.0 : sum / n;
}

/// 0 / 1 float mask, Gaussian-blurred (a smooth cost around the optimum).
inline cv::Mat blurred_mask(const cv::Mat& mask, double sigma) {
  cv::Mat f;
  const cv::Mat inside = mask != 0;
  inside.convertTo(f, CV_32F, 1.0 / 255.0);
  if (sigma > 0) cv::GaussianBlur(f, f, cv::Size(0, 0), sigma, sigma, cv::BORDER_REPLICATE);
  return f;
}

}  // namespace ego_accuracy_detail

inline MaskShift align_masks(const cv::Mat& rendered, const cv::Mat& truth, const cv::Mat& care,
                             int search_px, double blur_px) {
  using ego_accuracy_detail::masked_cost;
  MaskShift out;
  if (truth.size() != care.size() || rendered.cols != truth.cols + 2 * search_px ||
      rendered.rows != truth.rows + 2 * search_px || cv::countNonZero(care) == 0)
    return out;
  const cv::Mat r = ego_accuracy_detail::blurred_mask(rendered, blur_px);
  const cv::Mat t = ego_accuracy_detail::blurred_mask(truth, blur_px);
  double best = 1e300;
  int bx = 0, by = 0;
  for (int sy = -search_px; sy <= search_px; ++sy)
    for (int sx = -search_px; sx <= search_px; ++sx) {
      const double c = masked_cost(r, t, care, sx + search_px, sy + search_px);
      if (c < best) best = c, bx = sx, by = sy;
    }
  if (std::abs(bx) == search_px || std::abs(by) == search_px) return out;
  double fx = bx, fy = by;
  for (int ky = -20; ky <= 20; ++ky)
    for (int kx = -20; kx <= 20; ++kx) {
      const double sx = bx + 0.05 * kx, sy = by + 0.05 * ky;
      const double c = masked_cost(r, t, care, sx + search_px, sy + search_px);
      if (c < best) best = c, fx = sx, fy = sy;
    }
  out.ok = true;
  out.dx = fx;
  out.dy = fy;
  out.cost = best;
  return out;
}

/// Measures every rendered frame of OUT/<log_id>/egoview (frames.json, <ts>.ego_map.png) of the
/// simulated log in `log_dir` against its truth folder `truth_dir` (LOGS_ROOT/<log_id>.truth).
/// Returns {"log_id", "camera", "max_range_m", "frames": [...], "mean": {...}} where "mean"
/// holds marking_on_paint (over all measured pixels of all frames), corner_offset_px (median
/// over all measured corners), occluded_marking_drawn with occluded_hidden_px and the counts.
nlohmann::json measure_ego_accuracy(const std::filesystem::path& out_root,
                                    const std::filesystem::path& truth_dir,
                                    const std::filesystem::path& log_dir, const Config& config,
                                    const std::filesystem::path& unoccluded_out_root = {});
nlohmann::json measure_ego_accuracy(const std::filesystem::path& out_root,
                                    const std::filesystem::path& truth_dir,
                                    const std::filesystem::path& log_dir, const EgoAccuracyOptions& options);

}  // namespace tbv
