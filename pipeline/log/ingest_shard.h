#pragma once
// The ingest shard: OUT/<log_id>/ingest/log.json, everything later stages need about a log so
// that none of them lists or re-parses the raw log folder (schema: docs/stages/ingest.md).
// Timestamps are int64 JSON integers everywhere (never doubles: they exceed 2^53); a reader that
// meets a non-integer timestamp rejects the file.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "geometry/pinhole_camera.h"
#include "geometry/se3.h"
#include "log/calibration.h"

namespace tbv {

inline constexpr int kIngestSchemaVersion = 1;
inline constexpr const char* kIngestSchemaName = "tbvgen.ingest.log";
inline constexpr const char* kIngestShardFile = "log.json";

/// Raw-log files, relative to the log folder.
struct LogFiles {
  std::string poses, extrinsics, intrinsics, vector_map, ground_height, sim2;
  bool operator==(const LogFiles&) const = default;
};

/// The config values the shard was built with (timestamps and durations in ns).
struct IngestSettings {
  double frame_spacing_m = 5.0;
  std::int64_t camera_sync_tolerance_ns = 25'000'000;
  std::int64_t pose_interpolation_max_gap_ns = 50'000'000;
  int warmup_casts = 10;
  double warmup_min_motion_m = 0.5;
  bool operator==(const IngestSettings&) const = default;
};

struct ShardImage {
  std::int64_t timestamp_ns = 0;
  std::int64_t dt_ns = 0;  // image - sweep
  std::string path;        // relative to the log folder
  bool operator==(const ShardImage&) const = default;
};

struct ShardSweep {
  std::int64_t timestamp_ns = 0;
  std::string path;  // sensors/lidar/<ts>.feather
  std::uint64_t points = 0;
  bool pose_available = false;   // a pose (exact or interpolated) exists at timestamp_ns
  bool camera_complete = false;  // every required camera has an image within tolerance
  bool is_frame = false;
  bool is_cast = false;  // ray-cast by the BEV loop (frames and warm-up casts)
  /// One entry per camera with images (absent when the log has no images); nullopt = no image
  /// within tolerance.
  std::map<std::string, std::optional<ShardImage>> images;
  bool operator==(const ShardSweep&) const = default;
};

struct ShardPose {
  std::int64_t timestamp_ns = 0;
  QuatPose city_SE3_ego;
  bool interpolated = false;
  bool operator==(const ShardPose&) const = default;
};

struct ShardFrame {
  int index = 0;                  // 0-based frame number in the log
  std::int64_t timestamp_ns = 0;  // LiDAR timestamp
  std::size_t sweep_index = 0;    // into sweeps
  QuatPose city_SE3_ego;          // pose at the LiDAR timestamp
  bool operator==(const ShardFrame&) const = default;
};

struct ShardCast {
  std::int64_t timestamp_ns = 0;
  std::size_t sweep_index = 0;
  bool operator==(const ShardCast&) const = default;
};

struct IngestShard {
  int schema_version = kIngestSchemaVersion;
  std::string log_id;
  std::string city;
  LogFiles files;
  bool cameras_present = false;  // false: the log has no images (map-only processing)
  std::vector<std::string> required_cameras;
  IngestSettings settings;
  Calibration calibration;
  std::vector<ShardSweep> sweeps;       // time order
  std::vector<ShardPose> poses;         // every sweep and every matched image timestamp, sorted, unique
  std::vector<ShardFrame> frames;       // time order
  std::vector<ShardCast> warmup_casts;  // casts that are not frames, time order

  /// The pose stored for exactly this timestamp, or nullptr.
  const ShardPose* find_pose(std::int64_t timestamp_ns) const;
  /// find_pose() or tbv::Error(log_id, "no pose at ...").
  SE3 city_SE3_ego(std::int64_t timestamp_ns) const;
  /// The calibrated camera, or tbv::Error(log_id, "camera '...' is not calibrated").
  PinholeCamera camera(const std::string& name) const;
  bool operator==(const IngestShard&) const = default;
};

nlohmann::json to_json(const IngestShard& shard);
/// Validates the schema name and version and every field's type; tbv::Error(where, ...).
IngestShard ingest_shard_from_json(const nlohmann::json& json, const std::string& where);

/// Writes <dir>/log.json atomically (2-space indented JSON, trailing newline).
void write_ingest_shard(const std::filesystem::path& dir, const IngestShard& shard);
/// Reads <dir>/log.json (dir = OUT/<log_id>/ingest).
IngestShard load_ingest_shard(const std::filesystem::path& dir);

}  // namespace tbv
