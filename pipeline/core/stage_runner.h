#pragma once
// The uniform stage interface, in the spirit of PDAL's stages: a stage declares its name, a
// description, the config sections it reads and the earlier stages it consumes; the runner owns
// everything else — command line, config, threads, logging, per-log isolation, atomic output
// folders, manifest records, progress and the final summary — so every tbv-<stage> behaves
// the same way:
//
//   tbv-<stage> [--config FILE] --out OUT_ROOT [--threads N] [--quiet] LOG_DIR...
//
// For each LOG_DIR (a raw log folder named by its log id) the stage reads earlier outputs from
// OUT_ROOT/<log_id>/<earlier>/ and writes OUT_ROOT/<log_id>/<stage>/. The runner gives the stage
// an empty staging folder; when run() returns, the record is written into it and the folder is
// renamed into place, so a stage folder is either complete or absent. A failing log gets a
// folder holding only a "failed" record, and the other logs go on. Exit status: 0 when every log
// succeeded, 1 otherwise, 2 for usage errors.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/manifest.h"
#include "core/viewpoint.h"

namespace tbv {

namespace fs = std::filesystem;

struct StageContext {
  const Config& config;
  std::string log_id;
  fs::path log_dir;      // the raw log folder
  fs::path out_root;     // OUT_ROOT
  fs::path staging_dir;  // where this run writes its outputs (renamed to stage_dir on success)
  int threads = 0;       // 0 = all cores

  /// OUT_ROOT/<log_id>/<stage>/ of an earlier stage (its final location).
  fs::path stage_dir(const std::string& stage) const { return out_root / log_id / stage; }
};

/// What a stage run produced: the runner adds hashes of every file in the staging folder.
struct StageOutcome {
  std::vector<FileDigest> inputs;  // raw files read (digest_file(path, log_dir)) ...
  nlohmann::json summary = nlohmann::json::object();
  std::string summary_line;  // human summary for the log line, e.g. "12 frames, 3 warm-up"
};

class Stage {
 public:
  virtual ~Stage() = default;
  virtual std::string name() const = 0;         // "ingest" -> executable tbv-ingest
  virtual std::string description() const = 0;  // first paragraph of --help
  /// Config sections this stage reads; their hash goes into the record.
  virtual std::vector<std::string> config_sections() const = 0;
  /// The key of the config this stage's outputs depend on (record and --print-config-hash): the
  /// hash of its sections, plus the content of any data file a key names (override to add it).
  virtual std::string config_hash(const Config& config) const { return config.hash_of(config_sections()); }
  /// Earlier stages whose records must be ok (their record files are hashed as inputs). With
  /// optional_upstream_stages() this is the stage graph: the Makefile's per-log rules are
  /// generated from these declarations (corpus/stage_graph.h, tbv-stage-graph).
  virtual std::vector<std::string> upstream_stages() const { return {}; }
  /// Earlier stages that run first but may have failed or been skipped: this stage then still
  /// runs and records why the log is incomplete (the shard stage, for the manifest).
  virtual std::vector<std::string> optional_upstream_stages() const { return {}; }
  /// Whether a corpus of this viewpoint needs the stage (make skips it otherwise; run directly,
  /// a stage always runs). Ingest serves every view.
  virtual bool needed_for(Viewpoint /*viewpoint*/) const { return true; }
  /// Extra command-line options of this stage.
  virtual void add_options(CLI::App& /*app*/) {}
  /// Processes one log. Throws tbv::Error on any problem with this log.
  virtual StageOutcome run(const StageContext& context) = 0;
};

/// The whole main() of a stage executable.
int run_stage_main(Stage& stage, int argc, char** argv);

/// Finds configs/default.yaml: ./configs/default.yaml, then next to the executable's
/// ../../configs (the build tree), then the source tree recorded at build time.
fs::path default_config_path();

/// A data file a config key names (ortho.mask_dir, splits.official_list, ...): an absolute path as
/// it is; a relative one from the config file's folder, else from the shipped configs/ folder
/// (so a config elsewhere that sets `base: .../default.yaml` still finds the shipped files).
/// "" stays "" (no file).
fs::path resolve_config_file(const Config& config, const std::string& name);

}  // namespace tbv
