#pragma once
// tbv-rasterize: the unperturbed BEV map raster of every frame (docs/stages/rasterize.md), and
// the labels of real changes when annotations are configured. The input loading it shares with
// tbv-perturb and tbv-egoview is render/stage_support.h.
#include <string>
#include <vector>

#include "core/stage_runner.h"

namespace tbv {

class RasterizeStage : public Stage {
 public:
  std::string name() const override { return "rasterize"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return {"bev", "rasterize", "labels"}; }
  std::vector<std::string> upstream_stages() const override { return {"ingest"}; }
  bool needed_for(Viewpoint viewpoint) const override { return includes_bev(viewpoint); }
  void add_options(CLI::App& app) override;
  StageOutcome run(const StageContext& context) override;

 private:
  bool preview_ = false;
};

}  // namespace tbv
