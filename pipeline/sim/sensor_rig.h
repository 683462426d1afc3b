#pragma once
// The simulated sensor rig and its calibration tables: the procedural TbV-like rig (7 ring
// cameras, TbV image sizes, principal points deliberately off the image centre, 2 LiDARs), or
// the rig of a real log (stereo dropped, the six non-front cameras halved as TbV does).
// Also the sensor timing: cameras at 20 Hz with per-camera phases, LiDAR at 10 Hz.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "formats/feather.h"
#include "sim/sim_types.h"

namespace tbv::sim {

/// Calibration row order of TbV: ring cameras sorted by name (front_center first as in AV2).
const std::vector<std::string>& tbv_camera_order();

/// The truth.json forms of a pose ({qw, qx, qy, qz, tx_m, ty_m, tz_m}) and of a camera; the
/// readers throw tbv::Error (via nlohmann::json) on a missing field.
nlohmann::json pose_to_json(const SE3& pose);
SE3 pose_from_json(const nlohmann::json& j);
nlohmann::json camera_to_json(const SimCamera& camera);
SimCamera camera_from_json(const nlohmann::json& j);

SensorRig procedural_rig();
/// Reads <log>/calibration/{intrinsics,egovehicle_SE3_sensor}.feather.
SensorRig rig_from_log(const std::filesystem::path& log_dir);

feather::Table intrinsics_table(const SensorRig& rig);
feather::Table extrinsics_table(const SensorRig& rig);

struct SensorSchedule {
  std::vector<std::int64_t> lidar;                           // sweep timestamps (multiples of 1000 ns)
  std::map<std::string, std::vector<std::int64_t>> cameras;  // per camera exposure timestamps
  std::vector<std::int64_t> all;                             // every pose timestamp, sorted, unique
};

/// Timestamps in [start_ns, start_ns + duration): LiDAR every 100 ms (+ a seeded jitter of up to
/// 0.3 ms, rounded to whole microseconds), each camera every 1/rate s at its phase offset with a
/// few ns of seeded jitter (so camera stamps use all nanosecond digits, as real ones do).
SensorSchedule make_schedule(std::int64_t start_ns, double duration_s, const SensorRig& rig,
                             double camera_rate_hz, double lidar_rate_hz, std::uint64_t seed);

/// Adds the pandas schema metadata pyarrow writes, so the files look like the real ones.
void add_pandas_metadata(feather::Table& table);

}  // namespace tbv::sim
