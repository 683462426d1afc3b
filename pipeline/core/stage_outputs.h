#pragma once
// Where a stage's per-frame output files are. Every per-frame file is
// OUT/<log_id>/<stage>/<ts>.<file>.<ext>, and the extension is the stage's choice (tbv-ortho
// writes <ts>.sensor.jpg or <ts>.sensor.png after ortho.output_format), so no reader spells it:
// it asks the stage's record (core/manifest.h), which lists every file the stage wrote. This is
// the one way to find a stage's outputs; tbv-shard, tbv-report and tbv-accuracy use it.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>

namespace tbv {

class StageOutputs {
 public:
  /// Reads stage_dir/record.json: tbv::Error(stage_dir, ...) when it is missing or not ok.
  explicit StageOutputs(std::filesystem::path stage_dir);

  /// The stage's file "<ts>.<file>.<ext>" for frame ts (e.g. file "sensor" -> ".../ortho/
  /// 315966265259836000.sensor.png"), or nullopt when the stage wrote none for that frame.
  /// Files in subfolders (previews) are not frame outputs.
  std::optional<std::filesystem::path> find(std::int64_t timestamp_ns, std::string_view file) const;
  /// The same, but a missing file is a tbv::Error naming the stage folder, the frame and the file.
  std::filesystem::path frame_file(std::int64_t timestamp_ns, std::string_view file) const;

  const std::filesystem::path& dir() const { return dir_; }

 private:
  std::filesystem::path dir_;
  std::map<std::string, std::string, std::less<>> by_stem_;  // "<ts>.<file>" -> "<ts>.<file>.<ext>"
};

/// One lookup: StageOutputs(stage_dir).frame_file(timestamp_ns, file).
std::filesystem::path stage_frame_file(const std::filesystem::path& stage_dir, std::int64_t timestamp_ns,
                                       std::string_view file);

}  // namespace tbv
