// tbv-changefreq's command line: the shared options (core/tool_cli.h), the annotations, the tile
// size and the JSON report.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <exception>

#include "changefreq/change_frequency.h"
#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/logging.h"
#include "core/stage_runner.h"
#include "core/tool_cli.h"
#include "core/version.h"

namespace tbv {

int run_changefreq_main(int argc, char** argv) {
  ToolCli cli(
      {"tbv-changefreq",
       "Per city, the square tiles (default 30 m, Tile Coords = floor(city xy / 30 m)) that the logs' "
       "poses visit, the tiles where the annotation file places at least one change, and the share of "
       "visited tiles that changed (TbV paper, Table 2). A log's city comes from its map file names; an "
       "annotated log without a log folder is placed by its events' GPS positions (nearest TbV city), "
       "else in 'unknown'. Prints a table; --json writes the report (docs/stages/changefreq.md).",
       {"labels"},
       false});
  std::string annotations_path, json_path;
  std::vector<std::string> log_dirs;
  double tile_m = kDefaultTileM;
  cli.app().add_option(
      "--annotations", annotations_path,
      "TbV annotation file (tbv_val_split_annotations.json schema; default labels.annotations)");
  cli.app()
      .add_option("--tile-m", tile_m, "tile side in metres (default 30, the annotations' Tile Coords)")
      ->check(CLI::PositiveNumber);
  cli.app().add_option("--json", json_path, "also write the report as JSON to this file (atomically)");
  cli.app().add_option("logs", log_dirs, "Raw log folders (poses and map file names are read)");
  cli.app().footer(
      "Exit status: 0 on success, 1 when a log or the annotation file cannot be read (the report covers "
      "the other logs), 2 on usage errors, 3 when the JSON report cannot be written.");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    if (annotations_path.empty()) annotations_path = cli.config().option<std::string>("labels.annotations");
    if (annotations_path.empty() && log_dirs.empty()) {
      cli.error("give --annotations FILE (or labels.annotations) and/or LOG_DIRs");
      return kExitUsage;
    }
    AnnotationSet annotations;
    if (!annotations_path.empty()) {
      annotations = load_annotations(annotations_path);
      for (const auto& warning : annotations.warnings) spdlog::warn("{}", warning);
    }
    std::vector<LogTrajectory> trajectories;
    int failed = 0;
    for (const auto& dir : log_dirs) {
      fs::path path = dir;
      if (path.filename().empty()) path = path.parent_path();
      try {
        trajectories.push_back(read_log_trajectory(path));
        spdlog::info("{}: {} poses in {}", trajectories.back().log_id, trajectories.back().positions.size(),
                     trajectories.back().city);
      } catch (const std::exception& e) {
        cli.error(path.filename().string() + ": " + e.what());
        ++failed;
      }
    }
    const ChangeFrequency result = compute_change_frequency(annotations, trajectories, tile_m);
    std::printf("%s", change_frequency_table(result).c_str());
    if (!json_path.empty()) write_file_atomic(json_path, change_frequency_to_json(result).dump(1) + "\n");
    spdlog::info("{} log(s) read, {} failed; {} annotated log(s), {} event(s)", trajectories.size(), failed,
                 annotations.logs.size(), annotations.event_count());
    return failed == 0 ? kExitOk : kExitInputFailed;
  });
}

}  // namespace tbv
