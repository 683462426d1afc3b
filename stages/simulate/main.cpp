// tbv-simulate: writes a complete simulated log in the TbV on-disk layout plus its ground truth.
// See docs/stages/simulate.md.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <cstdio>
#include <iostream>

#include "core/config.h"
#include "core/error.h"
#include "core/tool_cli.h"
#include "sim/log_simulator.h"

int main(int argc, char** argv) {
  // The simulator's --config is its own schema (configs/sim.yaml), not the pipeline's declared
  // options, so it is an option of this program rather than the shared --config.
  tbv::ToolCli cli(
      {"tbv-simulate",
       "tbv-simulate: simulate a log (7 ring cameras, 2 LiDARs, poses, calibration, vector map, "
       "ground raster) in\nthe exact AV2/TbV layout, plus LOGS_ROOT/<log_id>.truth/ (truth.json, "
       "annotations.json, orthophoto.png).\nDeterministic: the same options give byte-identical "
       "files for any --threads. Prints the log id last.",
       {},
       /*threads=*/true});
  tbv::sim::SimOptions o;
  std::string out_root, from_log, config_path;
  double duration = 0, az_step = 0;
  int jpeg_quality = 0;
  std::uint64_t seed = 1;
  CLI::App& app = cli.app();
  app.add_option("--out", out_root,
                 "LOGS_ROOT: the log goes to LOGS_ROOT/<log_id>/, the truth to LOGS_ROOT/<log_id>.truth/")
      ->required();
  app.add_option(
      "--from-log", from_log,
      "real-log mode: take the map, ground raster, poses and calibration of this AV2/TbV log folder "
      "and simulate cameras (non-front cameras at half resolution, as TbV) and LiDAR on them");
  app.add_option("--seed", seed, "world/noise seed (default 1); also determines the log id");
  app.add_option(
      "--duration", duration,
      "seconds to simulate (default: sim.duration_s = 6 s procedural; the real pose span in real-log mode)");
  app.add_option("--changes", o.changes,
                 "world edits that make the map stale, e.g. "
                 "\"delete_crosswalk:1,insert_crosswalk:1,repaint:1,remove_line:1\"; "
                 "written to <log_id>.truth/annotations.json in the TbV annotation schema");
  app.add_option("--config", config_path,
                 "simulator config (configs/sim.yaml documents every key); built-in defaults if absent");
  app.add_option("--lidar-azimuth-step-deg", az_step,
                 "LiDAR azimuth step in degrees (default sim.lidar.azimuth_step_deg = 0.8)");
  app.add_option("--jpeg-quality", jpeg_quality, "JPEG quality 1..100 (default sim.jpeg_quality = 75)");
  app.footer(
      "Exit status: 0 on success, 1 when the log cannot be simulated (a bad --from-log log, a bad "
      "simulator config), 2 on usage errors, 3 when LOGS_ROOT cannot be written.");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    if (!config_path.empty()) tbv::sim::apply_config(tbv::Config::load_file(config_path), o);
    o.out_root = out_root;
    if (!from_log.empty()) o.from_log = from_log;
    o.seed = seed;
    if (duration > 0) o.duration_s = duration;
    if (az_step > 0) o.lidar.azimuth_step_deg = az_step;
    if (jpeg_quality > 0) o.jpeg_quality = jpeg_quality;
    const auto result = tbv::sim::simulate_log(o);
    spdlog::info(
        "{}: {} camera images ({:.1f} ms each), {} LiDAR sweeps, {} rays re-cast after slipping through the "
        "ground",
        result.log_id, result.camera_images, result.camera_ms_per_image, result.lidar_sweeps,
        result.slipped_rays_recast);
    std::cout << result.log_id << std::endl;
    return tbv::kExitOk;
  });
}
