// tbv-ingest: validate raw logs and write OUT/<log_id>/ingest/log.json (docs/stages/ingest.md).
#include "core/stage_runner.h"
#include "log/ingest_stage.h"

int main(int argc, char** argv) {
  tbv::IngestStage stage;
  return tbv::run_stage_main(stage, argc, argv);
}
