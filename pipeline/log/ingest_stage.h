#pragma once
// tbv-ingest: validates one raw log and writes OUT/<log_id>/ingest/log.json (the ingest shard,
// see ingest_shard.h and docs/stages/ingest.md): file layout, calibration, the pose at every
// sensor timestamp used, image <-> sweep synchronisation, the frame list and the warm-up cast
// schedule.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/options.h"
#include "core/stage_runner.h"
#include "log/frame_selection.h"
#include "log/ingest_shard.h"

namespace tbv {

/// The `ingest:` config section.
struct IngestOptions {
  IngestSettings settings;
  std::vector<std::string> required_cameras;
  bool require_camera_images = option_default<bool>("ingest.require_camera_images");
  /// official: a log listed in official_frames_file gets exactly its official frames (unlisted
  /// logs: computed); computed: always selected by frame_spacing_m, and the record says how many
  /// differ from the official list when the log is listed.
  enum class FrameSource { Official, Computed } frames = FrameSource::Official;
  std::filesystem::path official_frames_file;  // resolved ingest.official_frames; empty = no list
  static IngestOptions from_config(const Config& config);
};

struct IngestBuild {
  IngestShard shard;
  std::vector<FileDigest> inputs;                             // every raw file read (and the image listing)
  std::vector<std::string> warnings;                          // non-fatal findings
  std::map<std::string, std::size_t> images_per_camera;       // images listed per camera folder
  std::string frame_source = "computed";                      // "official" or "computed"
  std::optional<std::size_t> official_frames;                 // the log's official frame count, if listed
  std::optional<std::size_t> frames_differing_from_official;  // computed frames: |symmetric difference|
};

/// Builds the shard of the log at `log_dir` (everything but writing it). tbv::Error on bad input.
IngestBuild build_ingest_shard(const std::filesystem::path& log_dir, const std::string& log_id,
                               const IngestOptions& options);

class IngestStage : public Stage {
 public:
  std::string name() const override { return "ingest"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return {"ingest"}; }
  /// The ingest section and the content of the official frames file.
  std::string config_hash(const Config& config) const override;
  StageOutcome run(const StageContext& context) override;
};

}  // namespace tbv
