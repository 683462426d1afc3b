// tbv-ortho: the BEV sensor image of every frame (docs/stages/ortho.md).
#include "core/stage_runner.h"
#include "ortho/ortho_stage.h"

int main(int argc, char** argv) {
  tbv::OrthoStage stage;
  return tbv::run_stage_main(stage, argc, argv);
}
