#pragma once
// tbv-ortho: the BEV sensor image of every frame (docs/stages/ortho.md).
//   OUT/<log_id>/ortho/<ts>.sensor.jpg   (or .sensor.png with ortho.output_format: png)
//   OUT/<log_id>/ortho/<ts>.valid.png    255 observed, 128 filled, 0 never observed
//   OUT/<log_id>/ortho/frames.json       per-frame coverage (no timings)
//   OUT/<log_id>/ortho/preview/<ts>.png  with --preview: sensor | map | 50 % blend (or sensor | valid)
#include <cstdint>
#include <string>
#include <vector>

#include "core/stage_runner.h"

namespace tbv {

inline constexpr const char* kOrthoFramesFile = "frames.json";
inline constexpr const char* kOrthoFramesFormat = "tbvgen.ortho.frames/1";

/// The AV2 ring-camera order (docs/method.md §2.1), the last tie-break between views.
const std::vector<std::string>& ring_camera_order();
/// Index of a camera in that order; cameras not in it come after, in the order given.
int camera_order_index(const std::string& camera, const std::vector<std::string>& cameras);

/// "<ts>.sensor.jpg" or "<ts>.sensor.png".
std::string sensor_file_name(std::int64_t timestamp_ns, const std::string& output_format);

class OrthoStage : public Stage {
 public:
  std::string name() const override { return "ortho"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return {"bev", "ortho", "images"}; }
  std::vector<std::string> upstream_stages() const override { return {"ingest", "groundmesh"}; }
  bool needed_for(Viewpoint viewpoint) const override { return includes_bev(viewpoint); }
  void add_options(CLI::App& app) override;
  StageOutcome run(const StageContext& context) override;

 private:
  bool preview_ = false;
};

}  // namespace tbv
