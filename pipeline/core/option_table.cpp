// Every config key of the pipeline, declared once: type, default, check, help. The order and the
// defaults are those of configs/default.yaml, which explains each key at length (a test checks
// that the file documents exactly these keys with these defaults).
#include <cstdint>
#include <limits>

#include "core/options.h"

namespace tbv {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

OptionSpec spec_of(std::string key, OptionType type, nlohmann::json fallback, std::string help) {
  OptionSpec spec;
  spec.key = std::move(key);
  spec.type = type;
  spec.default_value = std::move(fallback);
  spec.help = std::move(help);
  return spec;
}
OptionSpec flag(std::string key, bool fallback, std::string help) {
  return spec_of(std::move(key), OptionType::Flag, fallback, std::move(help));
}
OptionSpec integer(std::string key, std::int64_t fallback, double min, double max, std::string help) {
  OptionSpec spec = spec_of(std::move(key), OptionType::Integer, fallback, std::move(help));
  spec.min = min;
  spec.max = max;
  return spec;
}
OptionSpec number(std::string key, double fallback, double min, double max, std::string help) {
  OptionSpec spec = spec_of(std::move(key), OptionType::Number, fallback, std::move(help));
  spec.min = min;
  spec.max = max;
  return spec;
}
/// A number > 0 (the commonest check: lengths, widths, weights).
OptionSpec positive(std::string key, double fallback, std::string help) {
  OptionSpec spec = number(std::move(key), fallback, 0.0, kInf, std::move(help));
  spec.min_exclusive = true;
  return spec;
}
OptionSpec word(std::string key, std::string fallback, std::vector<std::string> words, std::string help) {
  OptionSpec spec = spec_of(std::move(key), OptionType::Text, std::move(fallback), std::move(help));
  spec.words = std::move(words);
  return spec;
}
OptionSpec text(std::string key, std::string fallback, std::string help) {
  return spec_of(std::move(key), OptionType::Text, std::move(fallback), std::move(help));
}
OptionSpec text_list(std::string key, std::vector<std::string> fallback, std::string help) {
  return spec_of(std::move(key), OptionType::TextList, std::move(fallback), std::move(help));
}

std::vector<OptionSpec> build_table() {
  std::vector<OptionSpec> t;
  t.push_back(word("viewpoint", "both", {"bev", "egoview", "both"}, "the views the corpus is made of"));

  // ingest (docs/stages/ingest.md)
  t.push_back(
      number("ingest.frame_spacing_m", 5.0, 0, kInf, "a frame after strictly more 2-D motion than this"));
  t.push_back(
      number("ingest.camera_sync_tolerance_ms", 25.0, 0, kInf, "nearest image per camera within this"));
  t.push_back(number("ingest.pose_interpolation_max_gap_ms", 50.0, 0, kInf,
                     "interpolate a pose between neighbours at most this far apart"));
  t.push_back(integer("ingest.warmup_casts", 10, 0, 1e6, "casts (frames included) before warm-up stops"));
  t.push_back(number("ingest.warmup_min_motion_m", 0.5, 0, kInf, "2-D motion between warm-up casts"));
  t.push_back(text_list("ingest.required_cameras",
                        {"ring_rear_left", "ring_side_left", "ring_front_left", "ring_front_center",
                         "ring_front_right", "ring_side_right", "ring_rear_right"},
                        "cameras the corpus uses; a usable sweep has an image of each"));
  t.push_back(flag("ingest.require_camera_images", true, "a log without camera folders is an error"));
  t.push_back(text("ingest.official_frames", "tbv_eval_timestamps.json",
                   "official evaluation frames file (relative to the config's folder); \"\" = none"));
  t.push_back(word("ingest.frames", "official", {"official", "computed"},
                   "listed logs get their official frames, or frames by frame_spacing_m"));

  t.push_back(word("images.bad_image", "fail_log", {"fail_log", "skip"},
                   "a camera image that does not decode in full fails the log, or is left out"));

  t.push_back(positive("bev.resolution_m_per_px", 0.02, "BEV canvas resolution"));
  t.push_back(positive("bev.half_extent_m", 20.0, "BEV canvas half side"));

  // groundmesh (docs/stages/groundmesh.md)
  t.push_back(positive("groundmesh.cell_m", 1.0, "mesh cell side, aligned to multiples in city metres"));
  t.push_back(
      positive("groundmesh.frame_neighbourhood_m", 25.0, "half side of the meshed square around each cast"));
  t.push_back(word("groundmesh.edge", "extend", {"extend", "drop"},
                   "mesh corners of unknown height: filled from known cells nearby, or dropped (reference)"));
  t.push_back(
      integer("groundmesh.draco_position_bits", 0, 0, 30, "Draco position bits; 0 = from max_error_m"));
  t.push_back(positive("groundmesh.max_error_m", 0.005, "largest vertex error the encoded mesh may have"));
  t.push_back(word("groundmesh.draco_method", "edgebreaker", {"edgebreaker", "sequential"},
                   "Draco connectivity coding"));
  t.push_back(
      integer("groundmesh.draco_encoding_speed", 0, 0, 10, "Draco encoder speed (0 = best compression)"));
  t.push_back(
      integer("groundmesh.draco_decoding_speed", 0, 0, 10, "Draco decoder speed (0 = best compression)"));

  // ortho (docs/stages/ortho.md)
  t.push_back(word("ortho.mode", "raycast", {"raycast", "inverse"},
                   "cast camera rays onto the mesh, or project mesh points into the images"));
  t.push_back(integer("ortho.ring_buffer_per_camera", 10, 1, 1000, "latest casts kept per camera"));
  OptionSpec max_range =
      positive("ortho.max_range_m", 0, "longest ray kept: crop (the canvas), none, or metres");
  max_range.default_value = "crop";
  max_range.words = {"crop", "none"};
  t.push_back(std::move(max_range));
  t.push_back(positive("ortho.min_range_m", 0.01, "shortest ray kept"));
  t.push_back(flag("ortho.ground_filter", true, "drop ray hits far from the LiDAR ground"));
  t.push_back(number("ortho.ground_filter_threshold_m", 0.3, 0, kInf, "ground filter distance"));
  t.push_back(word("ortho.fill", "closing", {"closing", "linear_triangulation"}, "how gaps are filled"));
  t.push_back(integer("ortho.hole_fill_max_px", 8, 0, 64, "largest gap the fill closes"));
  t.push_back(word("ortho.output_format", "jpg", {"jpg", "png"}, "orthoimage file format"));
  t.push_back(integer("ortho.jpeg_quality", 90, 1, 100, "orthoimage JPEG quality"));
  t.push_back(
      integer("ortho.decode_scale", 0, 0, 8, "camera JPEG decode scale 1, 2, 4 or 8; 0 = from the range"));
  t.push_back(
      text("ortho.mask_dir", "masks", "per-camera ego-vehicle masks (relative to the config's folder)"));
  t.push_back(number("ortho.occlusion_epsilon_m", 0.01, 0, kInf, "depth slack of the occlusion test"));

  // rasterize (docs/stages/rasterize.md)
  t.push_back(flag("rasterize.reference_window_offset", false, "the reference's truncated canvas centre"));
  t.push_back(word("rasterize.entity_order", "id", {"id", "file"}, "drawing order of map entities"));
  t.push_back(positive("rasterize.line_width_m", 0.12, "lane marking width"));
  t.push_back(positive("rasterize.double_line_width_m", 0.24, "width of each line of a double marking"));
  t.push_back(positive("rasterize.double_line_offset_m", 0.152, "offset of the lines of a double marking"));
  t.push_back(positive("rasterize.dash_length_m", 1.0, "dash length"));
  t.push_back(positive("rasterize.dash_gap_m", 1.0, "gap between dashes"));
  t.push_back(positive("rasterize.crosswalk_stripe_m", 0.5, "crosswalk stripe width"));
  t.push_back(positive("rasterize.stop_line_width_m", 0.5, "stop line width"));
  t.push_back(flag("rasterize.draw_stop_lines", true, "draw stop lines"));
  t.push_back(integer("rasterize.boundary_samples", 100, 2, 100000, "samples along a lane boundary"));
  t.push_back(flag("rasterize.anti_alias", true, "anti-aliased drawing"));

  // perturb (docs/stages/perturb.md)
  t.push_back(positive("perturb.fringe_m", 15.0, "l-inf radius of the non-fringe region changes start in"));
  t.push_back(integer("perturb.walk_length", 3, 1, 1e6, "successor walk of the marking changes"));
  t.push_back(integer("perturb.bike_lane_walk_length", 5, 1, 1e6, "successor walk of add_bike_lane"));
  t.push_back(integer("perturb.max_attempts", 100, 1, 1e6, "attempts before a change is impossible"));
  t.push_back(
      positive("perturb.crosswalk_intersection_weight", 0.9, "sampling weight of intersection lanes"));
  t.push_back(positive("perturb.crosswalk_other_weight", 0.2, "sampling weight of other lanes"));
  t.push_back(
      integer("perturb.crosswalk_centerline_points", 50, 3, 1e6, "points of an inserted crosswalk's axis"));
  t.push_back(positive("perturb.crosswalk_width_mean_m", 3.5, "inserted crosswalk width, mean"));
  t.push_back(number("perturb.crosswalk_width_sigma_m", 1.0, 0, kInf, "inserted crosswalk width, sigma"));
  t.push_back(positive("perturb.crosswalk_width_min_m", 2.0, "inserted crosswalk width, lower clip"));
  t.push_back(positive("perturb.crosswalk_width_max_m", 4.0, "inserted crosswalk width, upper clip"));
  t.push_back(positive("perturb.crosswalk_max_iou", 0.05, "largest overlap with an existing crosswalk"));
  t.push_back(word("perturb.bike_lane_style", "split_lane", {"split_lane", "reference_overlay"},
                   "how add_bike_lane edits the map"));
  t.push_back(flag("perturb.structure_change_allows_implicit", true,
                   "an implicit boundary may take a structure change (the paper's rule)"));

  t.push_back(text("labels.annotations", "", "TbV annotation file of real changes; \"\" = none"));
  t.push_back(word("labels.rule", "paper", {"paper", "reference"}, "the distance rule of the labels"));

  t.push_back(text("splits.official_list", "tbv_splits.json", "official split lists; \"\" = none"));
  t.push_back(word("splits.unlisted", "default_split", {"default_split", "fail"},
                   "a log in no list goes to shard.default_split, or fails"));
  t.push_back(flag("splits.synthetic_val", false, "hold out the reference's 10 % of train as val"));

  t.push_back(integer("shard.max_bytes_per_shard", 1'000'000'000, 1, 9.0e18, "shard size cap"));
  t.push_back(word("shard.default_split", "train", {"train", "val", "test"}, "split of an unlisted log"));
  t.push_back(flag("shard.eval_splits_only_no_change", true, "val and test shards hold only the true map"));

  // egoview (docs/stages/egoview.md)
  t.push_back(text("egoview.camera", "ring_front_center", "the ego-view camera"));
  t.push_back(positive("egoview.near_plane_m", 0.5, "near clipping plane"));
  t.push_back(positive("egoview.line_width_m", 0.15, "lane marking width"));
  t.push_back(positive("egoview.double_line_offset_m", 0.19, "offset of the lines of a double marking"));
  t.push_back(positive("egoview.dash_length_m", 1.0, "dash length"));
  t.push_back(positive("egoview.dash_gap_m", 2.0, "gap between dashes"));
  t.push_back(positive("egoview.crosswalk_stripe_m", 0.5, "crosswalk stripe width"));
  t.push_back(integer("egoview.boundary_samples", 100, 2, 100000, "samples along a lane boundary"));
  t.push_back(positive("egoview.max_edge_m", 1.5, "longest triangle edge before subdivision"));
  t.push_back(positive("egoview.line_step_m", 0.5, "sampling step along a marking"));
  t.push_back(positive("egoview.drivable_area_range_m", 100.0, "drivable area drawn within this range"));
  t.push_back(flag("egoview.occlusion", true, "hide map entities behind the LiDAR depth"));
  t.push_back(number("egoview.slack_m", 3.0, 0, 1e6, "occlusion depth slack"));
  t.push_back(positive("egoview.slack_min_range_m", 30.0, "range beyond which the slack grows"));
  t.push_back(flag("egoview.draw_without_depth", false, "draw where the depth map is empty"));
  t.push_back(positive("egoview.gate_spacing_m", 0.1, "sampling step of the visible-change gate"));
  t.push_back(flag("egoview.gate_occlusion", true, "the gate counts only unoccluded samples"));
  t.push_back(flag("egoview.occlusion_aware_labels", true, "labels see only unoccluded changes"));

  t.push_back(integer("export.jpeg_quality", 95, 1, 100, "JPEG quality of the reference-layout export"));
  return t;
}

}  // namespace

const std::vector<OptionSpec>& declared_options() {
  static const std::vector<OptionSpec> table = build_table();
  return table;
}

}  // namespace tbv
