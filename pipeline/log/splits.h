#pragma once
// Which split (train, val, test) a log belongs to, and why.
//
// A TbV download keeps every log flat under one folder, so the folder cannot tell a log's split:
// the official TbV lists can (configs/tbv_splits.json, 799 train / 111 val / 133 test ids). An
// AV2-style dataset keeps logs under train/, val/ and test/ folders. The rule, in this order:
//   1. the log id is in the official list            -> that split      (source "official")
//   2. the log folder's parent is train, val or test -> that folder    (source "folder")
//   3. neither: splits.unlisted says                  default_split    (source "default")
//                                                     fail             (the log fails)
// Optionally (splits.synthetic_val) the reference's synthetic-validation protocol is marked: of
// the official list's train ids, sorted, the first floor(0.9 n) train and the rest validate
// (799 ids: 719 and 80). Such logs stay in split train (they keep their synthetic negatives,
// which is what that protocol validates on) and carry synthetic_val: true in the manifest.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "core/options.h"

namespace tbv {

/// The official split lists: {"train": [ids], "val": [ids], "test": [ids]} (other keys ignored).
struct OfficialSplits {
  std::map<std::string, std::string, std::less<>> split_of_id;
  std::vector<std::string> train_ids;  // sorted
  std::string file;                    // where they were read from ("" = no list)
  std::string sha256;                  // of that file

  /// Reads and validates the file; tbv::Error(path, ...) on a missing file, bad JSON, a non-string
  /// id, an invalid log id or an id listed twice.
  static OfficialSplits load(const std::filesystem::path& path);
  static OfficialSplits from_json(const nlohmann::json& doc, const std::string& where);
  std::size_t count(std::string_view split) const;
};

/// The reference's synthetic-validation ids: the last n - floor(0.9 n) of the sorted train ids.
std::vector<std::string> synthetic_val_ids(std::vector<std::string> train_ids);

/// The `splits:` config section (and shard.default_split, the split of case 3).
struct SplitPolicy {
  OfficialSplits official;  // empty when splits.official_list is ""
  enum class Unlisted { DefaultSplit, Fail } unlisted = Unlisted::DefaultSplit;
  std::string default_split = "train";
  bool synthetic_val = option_default<bool>("splits.synthetic_val");
  std::set<std::string, std::less<>> synthetic_val_set;  // filled when synthetic_val

  static SplitPolicy from_config(const Config& config);
  /// What the manifest records about the policy (list file and sha256, unlisted rule, counts).
  nlohmann::json to_json() const;
};

struct SplitDecision {
  std::string split;           // train / val / test (or default_split)
  std::string source;          // "official", "folder" or "default"
  bool synthetic_val = false;  // in the reference's synthetic-validation set
  std::string error;           // non-empty: the log has no split (splits.unlisted: fail)

  /// The log's manifest fields: split_source, and synthetic_val when the policy marks it.
  nlohmann::json manifest_fields(const SplitPolicy& policy) const;
};

/// The split of the log `log_id` whose raw folder is `log_dir` (rules above).
SplitDecision resolve_split(const SplitPolicy& policy, std::string_view log_id,
                            const std::filesystem::path& log_dir);

}  // namespace tbv
