#pragma once
// The shard stage: packs every (frame, variant) sample of every successful log into
// WebDataset tar shards and writes the corpus manifest, the commit record of a corpus.
//
//   OUT/shards/<prefix>-000000.tar ...   samples <log_id>/<ts>__<variant>.{sensor.jpg,valid.png,map.png,json}
//   OUT/manifest.json                    shards (sha256, bytes, samples), logs, counts, yields, failures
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

namespace tbv {

struct ShardOptions {
  std::string prefix = "tbv";
  std::size_t max_samples_per_shard = 1000;
  std::uint64_t max_bytes_per_shard = 1'000'000'000;
  /// Per-log stages whose records must all be ok for a log to enter the corpus.
  std::vector<std::string> required_stages = {"ingest", "groundmesh", "ortho", "rasterize", "perturb"};
  /// Split of a log whose parent folder is not train/val/test.
  std::string default_split = "train";
  /// Real val/test logs keep only the no_change variant (the reference's evaluation protocol).
  bool eval_splits_only_no_change = true;

  static ShardOptions from_config(const Config& config);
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
