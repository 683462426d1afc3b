#pragma once
// tbv-simulate's library entry point: builds a world (procedural town, or a real log's map,
// ground raster, poses and calibration), simulates the 7 ring cameras and the 2 LiDARs on it
// and writes LOGS_ROOT/<log_id>/ in the exact TbV layout plus LOGS_ROOT/<log_id>.truth/.
// Deterministic: the same options give byte-identical files for any thread count.
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "sim/camera_simulator.h"
#include "sim/lidar_simulator.h"
#include "sim/procedural_town.h"
#include "sim/texture_cache.h"
#include "sim/trajectory.h"
#include "sim/world_texture.h"

namespace tbv::sim {

/// World edits that make the map stale (--changes "delete_crosswalk:1,insert_crosswalk:1,...").
struct ChangeRequest {
  int delete_crosswalk = 0;  // crosswalk paint erased from the world, kept in the map
  int insert_crosswalk = 0;  // crosswalk painted in the world, absent from the map
  int repaint = 0;           // a lane line repainted (DASHED_WHITE -> SOLID_WHITE, else white -> yellow)
  int remove_line = 0;       // a painted lane line erased (map keeps its mark type)
  bool empty() const { return delete_crosswalk + insert_crosswalk + repaint + remove_line == 0; }
};
/// Parses "name:count,name:count"; throws tbv::Error("--changes", ...) on unknown names.
ChangeRequest parse_changes(const std::string& spec);

struct SimOptions {
  std::filesystem::path out_root;
  std::optional<std::filesystem::path> from_log;  // real-log mode
  std::uint64_t seed = 1;
  std::optional<double> duration_s;  // default: default_duration_s / real pose span
  std::string changes;
  double default_duration_s = 6.0;
  double camera_rate_hz = 20.0;
  double lidar_rate_hz = 10.0;
  int jpeg_quality = 75;
  std::string city = "PIT";           // a real AV2 city code (see docs)
  double cruise_speed_min_mps = 8.0;  // the seed picks the cruise speed in [min, max]
  double cruise_speed_max_mps = 12.0;
  double scene_radius_m = 120.0;      // true ground simulated this far around the drive
  double raster_margin_m = 5.0;       // written raster: NaN beyond this from the drivable area
  double orthophoto_m_per_px = 0.05;  // truth orthophoto PNG (0 = none)
  double orthophoto_margin_m = 20.0;
  bool write_cameras = true;
  bool write_lidar = true;
  TownParams town;
  DriveOptions drive;
  TextureParams texture;
  CameraRenderOptions camera;
  // Camera ground colours from the pre-filtered texture cache (false: analytic per pixel, ~4x slower).
  bool camera_texture_cache = true;
  TextureCacheOptions texture_cache;
  double texture_cache_window_s = 1.0;  // camera jobs run in windows; tiles unused for 2 windows are dropped
  LidarOptions lidar;
};

/// Applies the `sim:` section of a config (configs/sim.yaml) onto the defaults.
void apply_config(const Config& config, SimOptions& options);

struct SimResult {
  std::string log_id;
  std::filesystem::path log_dir;
  std::filesystem::path truth_dir;
  std::size_t camera_images = 0;
  std::size_t lidar_sweeps = 0;
  double camera_ms_per_image = 0;            // wall time of render + encode + write, averaged
  std::size_t texture_cache_peak_bytes = 0;  // largest camera texture cache held
  std::size_t texture_cache_tiles_filled = 0;
  std::uint64_t slipped_rays_recast = 0;  // camera + LiDAR rays re-cast after slipping through the ground
};

/// "TbV-shaped" id: 32 characters of [0-9A-Za-z] from stable_hash64(seed, mode), then
/// "__Sim_2026" (a suffix no real TbV log has, so simulated logs are never mistaken for real ones).
std::string make_log_id(std::uint64_t seed, const std::string& mode);

SimResult simulate_log(const SimOptions& options);

}  // namespace tbv::sim
