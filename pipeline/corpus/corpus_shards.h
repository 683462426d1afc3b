#pragma once
// The shard stage (per log): packs one log's frames into that log's own WebDataset tar shards
// and writes the log's shard record, the piece of the corpus manifest this log contributes.
//
//   OUT/shards/<log_id>-000.tar, -001.tar ...   a new shard when shard.max_bytes_per_shard would
//                                               be exceeded (a sample is never split)
//   OUT/<log_id>/shard/shards.json              the log's shard record (format tbvgen.log_shards/1)
//
// One sample per (frame, view), not per variant, so a frame's images are stored once:
//   BEV       <log_id>/<ts>__bev.{json, sensor.jpg, valid.png, map.<variant>.png ...}
//   ego-view  <log_id>/<ts>__ego.{json, sensor.jpg, map.<variant>.png ...}
// with one map per variant that exists for the frame (no_change always) and the labels and
// sidecars of every variant in the JSON (docs/stages/shard.md). The corpus manifest is merged
// from the shard records of all logs by tbv-manifest (corpus/corpus_manifest.h).
//
// Protocol: a shard whose new bytes equal the file already there is left alone (same bytes,
// same inode); before this stage changes or deletes any shard file it removes OUT/manifest.json,
// the commit record, which tbv-manifest writes again after every log's step.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "core/options.h"
#include "core/stage_runner.h"
#include "core/viewpoint.h"
#include "log/splits.h"

namespace tbv {

struct ShardOptions {
  std::uint64_t max_bytes_per_shard = 1'000'000'000;
  Viewpoint viewpoint = Viewpoint::Both;
  /// Where a log's split comes from (official list, folder, default): log/splits.h.
  SplitPolicy splits;
  /// Real val/test logs keep only the no_change variant (the reference's evaluation protocol).
  bool eval_splits_only_no_change = option_default<bool>("shard.eval_splits_only_no_change");

  static ShardOptions from_config(const Config& config);
  /// Per-log stages whose records must all be ok for a log to enter the corpus.
  std::vector<std::string> required_stages() const;
};

/// The config sections the shard stage reads itself (its upstream stages cover the rest).
inline const std::vector<std::string>& shard_config_sections() {
  static const std::vector<std::string> sections = {"viewpoint", "shard", "splits"};
  return sections;
}

/// OUT/shards/<log_id>-<index, 3 digits>.tar (more digits past 999).
std::string shard_file_name(const std::string& log_id, std::size_t index);
/// Whether `file_name` is one of this log's shards (exactly <log_id>-NNN.tar).
bool is_shard_of_log(const std::string& file_name, const std::string& log_id);

/// The log entry's "bad_images": what the stages that read camera images (ortho, egoview) left
/// out under images.bad_image: skip, from their record summaries ("images_bad", "bad_images"):
///   {"skipped": <sum over the stages>,
///    "stages": {"ortho": {"images": N, "listed": [{"path", "error"}, ...]}, "egoview": {...}}}
/// with at most kBadImagesListedPerStage images listed per stage (the stage record lists up to
/// 50). An image two stages left out counts once in each. A stage whose summary has no
/// "images_bad" is not listed.
nlohmann::json bad_images_entry(const std::vector<std::pair<std::string, nlohmann::json>>& stage_summaries);
inline constexpr std::size_t kBadImagesListedPerStage = 10;

/// OUT/<log_id>/shard/shards.json
std::filesystem::path log_shard_record_path(const std::filesystem::path& out_root, const std::string& log_id);

struct LogShardsResult {
  nlohmann::json record;           // the log's shard record (shards.json)
  std::vector<FileDigest> inputs;  // the upstream records it was made from
  std::size_t shards_written = 0;  // how many shard files changed (not part of the record:
  std::size_t shards_removed = 0;  // a resumed run must write the same record)
};

/// Writes the log's shards (leaving identical ones untouched) and returns its shard record;
/// throws tbv::Error when the log cannot enter the corpus (an upstream stage failed, an output
/// is missing), after deleting the log's old shards.
LogShardsResult write_log_shards(const StageContext& context, const ShardOptions& options);

/// The shard stage for the uniform stage runner (tbv-shard).
class ShardStage : public Stage {
 public:
  std::string name() const override { return "shard"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return shard_config_sections(); }
  /// The stages whose outputs it packs (ingest and groundmesh come with them); a failed one makes
  /// the log a failed entry of the shard record rather than stopping the step.
  std::vector<std::string> optional_upstream_stages() const override {
    return {"ortho", "rasterize", "perturb", "egoview"};
  }
  std::string config_hash(const Config& config) const override;
  StageOutcome run(const StageContext& context) override;
};

}  // namespace tbv
