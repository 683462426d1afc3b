#pragma once
// Finding the files of one raw AV2/TbV log folder (docs/log-format.md §1):
//   city_SE3_egovehicle.feather, calibration/{egovehicle_SE3_sensor,intrinsics}.feather,
//   map/{log_map_archive_*.json, *_ground_height_surface____*.npy, *___img_Sim2_city.json},
//   sensors/lidar/<ts>.feather, sensors/cameras/<camera>/<ts>.jpg
// Each map glob must match exactly one file. Timestamps in file names are parsed as int64 and
// sorted numerically. Log ids are never split on "__" (TbV ids contain it); the city comes from
// the text after "____" in the map name, else in the ground-height name.
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tbv {

namespace fs = std::filesystem;

struct TimestampedFile {
  std::int64_t timestamp_ns = 0;
  std::string path;  // relative to the log folder, '/' separated
  std::uint64_t bytes = 0;
  bool operator==(const TimestampedFile&) const = default;
};

struct LogLayout {
  fs::path log_dir;
  std::string city;  // "PIT", "MIA", ...
  // Paths relative to log_dir.
  std::string poses = "city_SE3_egovehicle.feather";
  std::string extrinsics = "calibration/egovehicle_SE3_sensor.feather";
  std::string intrinsics = "calibration/intrinsics.feather";
  std::string vector_map;
  std::string ground_height;
  std::string sim2;
  std::vector<TimestampedFile> sweeps;                          // time order
  std::map<std::string, std::vector<TimestampedFile>> cameras;  // folder name -> images, time order
  std::vector<std::string> warnings;                            // ignored stray files etc.

  fs::path file(const std::string& relative) const { return log_dir / relative; }
  bool has_camera_folders() const { return !cameras.empty(); }
};

/// Lists a log folder. Throws tbv::Error(path, problem) for a missing required file or folder, a
/// map glob matching zero or several files, an empty sensors/lidar, or a .feather/.jpg whose
/// name is not a timestamp. Files with other extensions are skipped with a warning.
LogLayout discover_log_layout(const fs::path& log_dir);

/// A base-10 int64 without sign or leading zeros ("315966265259836000"); nullopt otherwise.
std::optional<std::int64_t> parse_timestamp(std::string_view text);

/// The city code: the text after the first "____" in the vector-map file name up to the next
/// '_' or '.', else the text after the last "____" in the ground-height file name up to ".npy".
/// Known codes (ATX DTW MIA PAO PIT WDC) are preferred; tbv::Error(where, ...) if neither name
/// carries a code.
std::string city_from_map_names(std::string_view vector_map_name, std::string_view ground_height_name,
                                const std::string& where);

}  // namespace tbv
