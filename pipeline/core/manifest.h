#pragma once
// Stage records: what every stage run wrote, and from what. One record per (log, stage) at
// OUT/<log_id>/<stage>/record.json; it is written last, so a stage folder whose record says
// "ok" is complete. The record is the provenance (tool version, config hash, input hashes,
// output hashes) that make and the shard stage use to detect stale outputs.
// Records contain no timings or host names: the same inputs give byte-identical records.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace tbv {

struct FileDigest {
  std::string path;  // relative to the log folder (inputs) or the stage folder (outputs)
  std::string sha256;
  std::uint64_t bytes = 0;
};
/// Hashes a file; `relative_to` gives the path stored in the digest.
FileDigest digest_file(const std::filesystem::path& file, const std::filesystem::path& relative_to);

struct StageRecord {
  std::string stage;
  std::string log_id;
  std::string tool_version;
  std::string config_hash;  // hash of the config sections the stage reads
  std::vector<std::string> config_sections;
  std::string status = "ok";                          // "ok" or "failed"
  std::string error;                                  // one line, when failed
  std::vector<FileDigest> inputs;                     // raw log files and earlier stages' records
  std::vector<FileDigest> outputs;                    // every file the stage wrote (sorted by path)
  nlohmann::json summary = nlohmann::json::object();  // stage-specific counts

  bool ok() const { return status == "ok"; }
};

nlohmann::json to_json(const StageRecord& record);
StageRecord record_from_json(const nlohmann::json& json, const std::string& where);

/// OUT/<log_id>/<stage>/record.json
std::filesystem::path record_path(const std::filesystem::path& stage_dir);
void write_record(const std::filesystem::path& stage_dir, const StageRecord& record);
/// Reads a record; nullopt when the file does not exist; tbv::Error when it is unreadable.
std::optional<StageRecord> read_record(const std::filesystem::path& stage_dir);
/// Reads an earlier stage's record and requires status ok:
/// tbv::Error(path, "stage 'ingest' has not completed for this log") otherwise.
StageRecord require_ok_record(const std::filesystem::path& stage_dir);

}  // namespace tbv
