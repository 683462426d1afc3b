// tbv-perturb: the six synthetic map changes of every frame (docs/stages/perturb.md).
#include "core/stage_runner.h"
#include "perturb/perturb_stage.h"

int main(int argc, char** argv) {
  tbv::PerturbStage stage;
  return tbv::run_stage_main(stage, argc, argv);
}
