// tbv-rasterize: the BEV map raster of every frame (docs/stages/rasterize.md).
#include "core/stage_runner.h"
#include "render/rasterize_stage.h"

int main(int argc, char** argv) {
  tbv::RasterizeStage stage;
  return tbv::run_stage_main(stage, argc, argv);
}
