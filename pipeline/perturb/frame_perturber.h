#pragma once
// One frame's negatives, their rasters and the per-log yield table.
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "perturb/perturbations.h"
#include "render/bev_canvas.h"
#include "render/map_rasterizer.h"

namespace tbv {

/// The perturbations of the local map `base` of one frame, in kSyntheticChanges order, each
/// seeded by perturbation_seed(log_id, timestamp_ns, class index, perturb_config_hash).
std::vector<Perturbation> perturb_frame(const LocalMap& base, const PerturbOptions& options,
                                        const std::string& log_id, std::int64_t timestamp_ns,
                                        const std::string& perturb_config_hash);

/// The pixel rows of `canvas` where the negative of `p` can differ from its positive: the rows of
/// its change box grown by `margin_m` (strokes, round caps and the anti-aliasing fringe of the
/// changed entities stay within 0.3 m of their geometry). All rows when the box is empty.
cv::Range dirty_rows(const Perturbation& p, const BevCanvas& canvas, double margin_m = 1.0);

/// Frames x change type counts of one log (the paper's Appendix J table).
class PerturbYields {
 public:
  /// Counts one frame's results (status per type, reasons of the impossible ones).
  void add_frame(const std::vector<Perturbation>& frame);
  void merge(const PerturbYields& other);

  int frames() const { return frames_; }
  int examples(ChangeType type) const;
  /// examples / frames (0 without frames).
  double share(ChangeType type) const;
  const std::map<std::string, int>& impossible_reasons(ChangeType type) const;

  /// {"format", "log_id", "frames", "change_types": [{change_type, class_index, examples,
  ///  share_of_frames, impossible: {reason: count}}]} (no_change first: every frame).
  nlohmann::json to_json(const std::string& log_id) const;
  /// The counts only, for the stage record's summary: {"frames", "<change>": examples, ...}.
  nlohmann::json summary_json() const;
  /// A printable table, one line per type: "delete_lane_marking   19  95.0%".
  std::string table() const;

 private:
  int frames_ = 0;
  std::array<int, kChangeTypeCount> examples_{};  // by class index
  std::array<std::map<std::string, int>, kChangeTypeCount> reasons_{};
};

/// The preview contact sheet: the positive raster, then each negative (a dark tile with its
/// reason for an impossible one), each downscaled to `tile_px` with the change box outlined in
/// magenta and the change name written on the tile.
cv::Mat contact_sheet(const cv::Mat& positive, const std::vector<Perturbation>& perturbations,
                      const std::vector<cv::Mat>& negatives, const BevCanvas& canvas, int tile_px = 400);

}  // namespace tbv
