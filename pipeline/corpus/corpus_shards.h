#pragma once
// The shard stage: packs every (frame, view, variant) sample of every successful log into
// WebDataset tar shards and writes the corpus manifest, the commit record of a corpus.
//
//   OUT/shards/<prefix>-000000.tar ...   BEV samples
//   <log_id>/<ts>__<variant>.{json,map.png,sensor.jpg,valid.png}
//                                        ego-view samples
//                                        <log_id>/<ts>__ego__<variant>.{json,ego_map.png,ego_sensor.jpg}
//   OUT/manifest.json                    shards (sha256, bytes, samples), logs, counts, yields, failures
//
// The config's `viewpoint` (bev, egoview, both) says which views are packed and so which
// stages a log needs (docs/stages/shard.md).
//
// Protocol: the old manifest is removed first, shards are written atomically one by one, shards
// no longer listed are deleted, and the manifest is written last — a reader that sees a
// manifest sees exactly the shards it lists.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/viewpoint.h"

namespace tbv {

struct ShardOptions {
  std::string prefix = "tbv";
  std::size_t max_samples_per_shard = 1000;
  std::uint64_t max_bytes_per_shard = 1'000'000'000;
  Viewpoint viewpoint = Viewpoint::Both;
  /// Split of a log whose parent folder is not train/val/test.
  std::string default_split = "train";
  /// Real val/test logs keep only the no_change variant (the reference's evaluation protocol).
  bool eval_splits_only_no_change = true;

  static ShardOptions from_config(const Config& config);
  /// Per-log stages whose records must all be ok for a log to enter the corpus.
  std::vector<std::string> required_stages() const;
};

/// One input log: its raw folder (for the id and the split) and its outputs under OUT/<id>/.
struct CorpusLog {
  std::string log_id;
  std::string split;
  std::filesystem::path out_dir;
};

/// Split from the raw log folder's parent name (train/val/test), else `fallback`.
std::string split_of_log_dir(const std::filesystem::path& log_dir, const std::string& fallback);

struct CorpusResult {
  nlohmann::json manifest;
  std::size_t logs_ok = 0, logs_failed = 0, frames = 0, samples = 0, shards = 0;
};

/// Builds the shards and the manifest for `logs` (sorted by id inside). Throws tbv::Error only
/// for problems of the corpus as a whole (cannot write OUT); a bad log is listed as failed.
CorpusResult write_corpus(const std::vector<CorpusLog>& logs, const std::filesystem::path& out_root,
                          const ShardOptions& options, const std::string& config_hash);

/// The human summary printed at the end of a corpus run (counts per split and variant, yields).
std::string corpus_summary(const CorpusResult& result);

/// The whole main() of tbv-shard.
int run_shard_main(int argc, char** argv);

}  // namespace tbv
