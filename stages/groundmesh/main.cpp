// tbv-groundmesh: the Draco ground mesh of each log (docs/stages/groundmesh.md).
#include "core/stage_runner.h"
#include "ortho/groundmesh_stage.h"

int main(int argc, char** argv) {
  tbv::GroundMeshStage stage;
  return tbv::run_stage_main(stage, argc, argv);
}
