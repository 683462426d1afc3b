#include "core/manifest.h"

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"

namespace tbv {

FileDigest digest_file(const std::filesystem::path& file, const std::filesystem::path& relative_to) {
  FileDigest digest;
  digest.path =
      relative_to.empty() ? file.generic_string() : file.lexically_relative(relative_to).generic_string();
  digest.sha256 = sha256_file(file);
  std::error_code ec;
  digest.bytes = std::filesystem::file_size(file, ec);
  if (ec) fail(file.string(), "cannot stat: {}", ec.message());
  return digest;
}

namespace {

nlohmann::json digests_to_json(const std::vector<FileDigest>& digests) {
  nlohmann::json array = nlohmann::json::array();
  for (const auto& d : digests) array.push_back({{"path", d.path}, {"sha256", d.sha256}, {"bytes", d.bytes}});
  return array;
}

std::vector<FileDigest> digests_from_json(const nlohmann::json& array) {
  std::vector<FileDigest> digests;
  for (const auto& item : array)
    digests.push_back({item.at("path").get<std::string>(), item.at("sha256").get<std::string>(),
                       item.at("bytes").get<std::uint64_t>()});
  return digests;
}

}  // namespace

nlohmann::json to_json(const StageRecord& record) {
  nlohmann::json json = {
      {"format", "tbvgen.stage_record/1"},
      {"stage", record.stage},
      {"log_id", record.log_id},
      {"tool_version", record.tool_version},
      {"config_hash", record.config_hash},
      {"config_sections", record.config_sections},
      {"status", record.status},
      {"inputs", digests_to_json(record.inputs)},
      {"outputs", digests_to_json(record.outputs)},
      {"summary", record.summary},
  };
  if (!record.error.empty()) json["error"] = record.error;
  return json;
}

StageRecord record_from_json(const nlohmann::json& json, const std::string& where) {
  try {
    StageRecord record;
    record.stage = json.at("stage").get<std::string>();
    record.log_id = json.at("log_id").get<std::string>();
    record.tool_version = json.at("tool_version").get<std::string>();
    record.config_hash = json.at("config_hash").get<std::string>();
    record.config_sections = json.at("config_sections").get<std::vector<std::string>>();
    record.status = json.at("status").get<std::string>();
    record.error = json.value("error", std::string{});
    record.inputs = digests_from_json(json.at("inputs"));
    record.outputs = digests_from_json(json.at("outputs"));
    record.summary = json.value("summary", nlohmann::json::object());
    return record;
  } catch (const nlohmann::json::exception& e) {
    fail(where, "not a valid stage record: {}", e.what());
  }
}

std::filesystem::path record_path(const std::filesystem::path& stage_dir) {
  return stage_dir / "record.json";
}

void write_record(const std::filesystem::path& stage_dir, const StageRecord& record) {
  write_file_atomic(record_path(stage_dir), to_json(record).dump(2) + "\n");
}

std::optional<StageRecord> read_record(const std::filesystem::path& stage_dir) {
  const auto path = record_path(stage_dir);
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) return std::nullopt;
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    fail(path.string(), "malformed JSON: {}", e.what());
  }
  return record_from_json(json, path.string());
}

StageRecord require_ok_record(const std::filesystem::path& stage_dir) {
  const auto record = read_record(stage_dir);
  const std::string stage = stage_dir.filename().string();
  if (!record) fail(record_path(stage_dir).string(), "stage '{}' has not run for this log", stage);
  if (!record->ok())
    fail(record_path(stage_dir).string(), "stage '{}' failed for this log: {}", stage, record->error);
  return *record;
}

}  // namespace tbv
