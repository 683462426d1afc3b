// tbv-egoview: the map drawn in the front-centre camera with LiDAR-depth occlusion, its six
// synthetic negatives and the camera image of every frame (docs/stages/egoview.md).
#include "core/stage_runner.h"
#include "egoview/egoview_stage.h"

int main(int argc, char** argv) {
  tbv::EgoViewStage stage;
  return tbv::run_stage_main(stage, argc, argv);
}
