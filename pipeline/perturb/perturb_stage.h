#pragma once
// tbv-perturb: the six synthetic negatives of every frame (docs/stages/perturb.md):
// <ts>.<change>.map.png + <ts>.<change>.json sidecars, yields.json, and with --preview a
// contact sheet per frame under preview/.
#include <string>
#include <vector>

#include "core/stage_runner.h"

namespace tbv {

class PerturbStage : public Stage {
 public:
  std::string name() const override { return "perturb"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return {"bev", "rasterize", "perturb"}; }
  std::vector<std::string> upstream_stages() const override { return {"ingest"}; }
  bool needed_for(Viewpoint viewpoint) const override { return includes_bev(viewpoint); }
  void add_options(CLI::App& app) override;
  StageOutcome run(const StageContext& context) override;

 private:
  bool preview_ = false;
};

}  // namespace tbv
