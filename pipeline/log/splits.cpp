#include "log/splits.h"

#include <algorithm>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "core/log_id.h"
#include "core/stage_runner.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* kSplitNames[] = {"train", "val", "test"};

bool is_split_name(std::string_view name) {
  return std::find(std::begin(kSplitNames), std::end(kSplitNames), name) != std::end(kSplitNames);
}

/// train/val/test when the log folder's parent has that name (the AV2 layout), else "".
std::string split_of_parent_folder(const fs::path& log_dir) {
  fs::path dir = log_dir;
  if (dir.filename().empty()) dir = dir.parent_path();
  const std::string parent = dir.parent_path().filename().string();
  return is_split_name(parent) ? parent : std::string();
}

}  // namespace

OfficialSplits OfficialSplits::from_json(const json& doc, const std::string& where) {
  TBV_CHECK(doc.is_object(), where, "expected an object with train, val and test lists of log ids");
  OfficialSplits splits;
  splits.file = where;
  for (const char* split : kSplitNames) {
    TBV_CHECK(doc.contains(split) && doc[split].is_array(), where, "'{}' must be a list of log ids", split);
    for (const json& id : doc[split]) {
      TBV_CHECK(id.is_string(), where, "'{}' holds a non-string log id {}", split, id.dump());
      const std::string log_id = id.get<std::string>();
      TBV_CHECK(is_valid_log_id(log_id), where, "'{}' holds an invalid log id '{}'", split, log_id);
      const auto [it, added] = splits.split_of_id.emplace(log_id, split);
      TBV_CHECK(added, where, "log id '{}' is listed twice ({} and {})", log_id, it->second, split);
      if (std::string_view(split) == "train") splits.train_ids.push_back(log_id);
    }
  }
  std::sort(splits.train_ids.begin(), splits.train_ids.end());
  return splits;
}

OfficialSplits OfficialSplits::load(const fs::path& path) {
  const std::string bytes = read_file(path);
  json doc;
  try {
    doc = json::parse(bytes);
  } catch (const json::exception& e) {
    fail(path.string(), "malformed JSON: {}", e.what());
  }
  OfficialSplits splits = from_json(doc, path.string());
  splits.sha256 = sha256_hex(bytes);
  return splits;
}

std::size_t OfficialSplits::count(std::string_view split) const {
  return static_cast<std::size_t>(std::count_if(split_of_id.begin(), split_of_id.end(),
                                                [&](const auto& entry) { return entry.second == split; }));
}

std::vector<std::string> synthetic_val_ids(std::vector<std::string> train_ids) {
  std::sort(train_ids.begin(), train_ids.end());
  // The reference keeps the first int(0.9 n) sorted ids for training (integer arithmetic: no
  // rounding surprise at n = 799 -> 719).
  const std::size_t keep = train_ids.size() * 9 / 10;
  return {train_ids.begin() + static_cast<std::ptrdiff_t>(keep), train_ids.end()};
}

SplitPolicy SplitPolicy::from_config(const Config& config) {
  SplitPolicy policy;
  const std::string where = config.origin();
  const std::string list = config.option<std::string>("splits.official_list");
  if (!list.empty()) policy.official = OfficialSplits::load(resolve_config_file(config, list));
  const std::string unlisted = config.option<std::string>("splits.unlisted");
  if (unlisted == "default_split") {
    policy.unlisted = Unlisted::DefaultSplit;
  } else if (unlisted == "fail") {
    policy.unlisted = Unlisted::Fail;
  } else {
    fail(where, "splits.unlisted must be default_split or fail, not '{}'", unlisted);
  }
  policy.default_split = config.option<std::string>("shard.default_split");
  TBV_CHECK(is_split_name(policy.default_split), where,
            "shard.default_split must be train, val or test, not '{}'", policy.default_split);
  policy.synthetic_val = config.option<bool>("splits.synthetic_val");
  if (policy.synthetic_val) {
    TBV_CHECK(!policy.official.file.empty(), where,
              "splits.synthetic_val needs splits.official_list (it splits the list's train ids)");
    for (auto& id : synthetic_val_ids(policy.official.train_ids))
      policy.synthetic_val_set.insert(std::move(id));
  }
  return policy;
}

json SplitPolicy::to_json() const {
  json out = {{"official_list",
               official.file.empty() ? json(nullptr) : json(fs::path(official.file).filename().string())},
              {"official_list_sha256", official.sha256.empty() ? json(nullptr) : json(official.sha256)},
              {"unlisted", unlisted == Unlisted::Fail ? "fail" : "default_split"},
              {"default_split", default_split},
              {"synthetic_val", synthetic_val}};
  if (!official.file.empty())
    out["official_counts"] = {
        {"train", official.count("train")}, {"val", official.count("val")}, {"test", official.count("test")}};
  if (synthetic_val) {
    out["synthetic_val_rule"] = "last n - floor(0.9 n) of the official list's sorted train ids";
    out["synthetic_val_ids"] = synthetic_val_set.size();
  }
  return out;
}

json SplitDecision::manifest_fields(const SplitPolicy& policy) const {
  json fields = {{"split_source", source}};
  if (policy.synthetic_val) fields["synthetic_val"] = synthetic_val;
  return fields;
}

SplitDecision resolve_split(const SplitPolicy& policy, std::string_view log_id, const fs::path& log_dir) {
  SplitDecision decision;
  if (const auto it = policy.official.split_of_id.find(log_id); it != policy.official.split_of_id.end()) {
    decision.split = it->second;
    decision.source = "official";
    decision.synthetic_val = policy.synthetic_val_set.count(log_id) > 0;
    return decision;
  }
  if (std::string folder = split_of_parent_folder(log_dir); !folder.empty()) {
    decision.split = std::move(folder);
    decision.source = "folder";
    return decision;
  }
  decision.split = policy.default_split;
  decision.source = "default";
  if (policy.unlisted == SplitPolicy::Unlisted::Fail)
    decision.error = fmt::format(
        "{}: not in the official split list {} and not under a train/val/test folder (splits.unlisted: fail)",
        log_dir.string(), policy.official.file.empty() ? "(none configured)" : policy.official.file);
  return decision;
}

}  // namespace tbv
