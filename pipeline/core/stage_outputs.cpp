#include "core/stage_outputs.h"

#include <fmt/format.h>

#include "core/error.h"
#include "core/manifest.h"

namespace tbv {

namespace fs = std::filesystem;

StageOutputs::StageOutputs(fs::path stage_dir) : dir_(std::move(stage_dir)) {
  const StageRecord record = require_ok_record(dir_);
  for (const FileDigest& output : record.outputs) {
    const std::string& name = output.path;
    if (name.find('/') != std::string::npos) continue;  // a subfolder: not a frame output
    const auto dot = name.rfind('.');
    if (dot == std::string::npos || dot == 0) continue;
    by_stem_.emplace(name.substr(0, dot), name);
  }
}

std::optional<fs::path> StageOutputs::find(std::int64_t timestamp_ns, std::string_view file) const {
  const auto it = by_stem_.find(fmt::format("{}.{}", timestamp_ns, file));
  if (it == by_stem_.end()) return std::nullopt;
  return dir_ / it->second;
}

fs::path StageOutputs::frame_file(std::int64_t timestamp_ns, std::string_view file) const {
  auto path = find(timestamp_ns, file);
  if (!path) fail(dir_.string(), "the stage wrote no '{}' file for frame {}", file, timestamp_ns);
  return *path;
}

fs::path stage_frame_file(const fs::path& stage_dir, std::int64_t timestamp_ns, std::string_view file) {
  return StageOutputs(stage_dir).frame_file(timestamp_ns, file);
}

}  // namespace tbv
