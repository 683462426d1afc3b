#include "log/log_layout.h"

#include <fmt/ranges.h>
#include <fnmatch.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <array>
#include <charconv>

#include "core/error.h"

namespace tbv {

namespace {

constexpr std::array<std::string_view, 6> kKnownCities = {"ATX", "DTW", "MIA", "PAO", "PIT", "WDC"};

bool is_known_city(std::string_view code) {
  return std::find(kKnownCities.begin(), kKnownCities.end(), code) != kKnownCities.end();
}

bool is_city_like(std::string_view code) {
  return !code.empty() && code.size() <= 8 &&
         std::all_of(code.begin(), code.end(), [](char c) { return c >= 'A' && c <= 'Z'; });
}

std::string_view city_in_map_name(std::string_view name) {
  const auto pos = name.find("____");
  if (pos == std::string_view::npos) return {};
  std::string_view rest = name.substr(pos + 4);
  return rest.substr(0, rest.find_first_of("_."));
}

std::string_view city_in_ground_name(std::string_view name) {
  const auto pos = name.rfind("____");
  if (pos == std::string_view::npos) return {};
  std::string_view rest = name.substr(pos + 4);
  return rest.substr(0, rest.find('.'));
}

bool ends_with(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

// The one file in map/ whose name matches the shell glob (as the av2 map API requires).
std::string find_unique_map_file(const fs::path& map_dir, const char* glob) {
  std::vector<std::string> matches;
  for (const auto& entry : fs::directory_iterator(map_dir)) {
    const std::string name = entry.path().filename().string();
    if (entry.is_regular_file() && ::fnmatch(glob, name.c_str(), FNM_PERIOD) == 0) matches.push_back(name);
  }
  std::sort(matches.begin(), matches.end());
  if (matches.empty()) fail(map_dir.string(), "no file matches '{}'", glob);
  if (matches.size() > 1)
    fail(map_dir.string(), "{} files match '{}' (exactly one expected): {}", matches.size(), glob,
         fmt::join(matches, ", "));
  return "map/" + matches.front();
}

// Timestamped files with the given extension in `dir`, numerically sorted.
std::vector<TimestampedFile> list_timestamped(const fs::path& dir, const std::string& relative_dir,
                                              std::string_view extension,
                                              std::vector<std::string>& warnings) {
  std::vector<TimestampedFile> files;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (!entry.is_regular_file() || !ends_with(name, extension)) {
      warnings.push_back(fmt::format("{}/{}: not a {} file, ignored", relative_dir, name, extension));
      continue;
    }
    const auto ts = parse_timestamp(std::string_view(name).substr(0, name.size() - extension.size()));
    if (!ts) fail((dir / name).string(), "file name is not a nanosecond timestamp");
    files.push_back(TimestampedFile{*ts, relative_dir + "/" + name, entry.file_size()});
  }
  std::sort(files.begin(), files.end(), [](const TimestampedFile& a, const TimestampedFile& b) {
    return a.timestamp_ns < b.timestamp_ns;
  });
  return files;
}

void require_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) fail(path.string(), "required file is missing");
}

void require_directory(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_directory(path, ec)) fail(path.string(), "required folder is missing");
}

}  // namespace

std::optional<std::int64_t> parse_timestamp(std::string_view text) {
  if (text.empty() || (text.size() > 1 && text.front() == '0')) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return std::nullopt;
  std::int64_t value = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (ec != std::errc() || end != text.data() + text.size()) return std::nullopt;  // overflow
  return value;
}

std::string city_from_map_names(std::string_view vector_map_name, std::string_view ground_height_name,
                                const std::string& where) {
  const std::array<std::string_view, 2> candidates = {city_in_map_name(vector_map_name),
                                                      city_in_ground_name(ground_height_name)};
  for (const auto code : candidates)
    if (is_known_city(code)) return std::string(code);
  for (const auto code : candidates)
    if (is_city_like(code)) {
      spdlog::warn("{}: city code '{}' is not one of the six AV2 cities", where, code);
      return std::string(code);
    }
  fail(where, "cannot tell the city: neither '{}' nor '{}' carries '____<CITY>'", vector_map_name,
       ground_height_name);
}

LogLayout discover_log_layout(const fs::path& log_dir) {
  LogLayout layout;
  layout.log_dir = log_dir;
  require_directory(log_dir);
  require_file(layout.file(layout.poses));
  require_file(layout.file(layout.extrinsics));
  require_file(layout.file(layout.intrinsics));

  const fs::path map_dir = log_dir / "map";
  require_directory(map_dir);
  layout.vector_map = find_unique_map_file(map_dir, "log_map_archive_*.json");
  layout.ground_height = find_unique_map_file(map_dir, "*_ground_height_surface____*.npy");
  layout.sim2 = find_unique_map_file(map_dir, "*___img_Sim2_city.json");
  layout.city = city_from_map_names(fs::path(layout.vector_map).filename().string(),
                                    fs::path(layout.ground_height).filename().string(), map_dir.string());

  const fs::path lidar_dir = log_dir / "sensors" / "lidar";
  require_directory(lidar_dir);
  layout.sweeps = list_timestamped(lidar_dir, "sensors/lidar", ".feather", layout.warnings);
  if (layout.sweeps.empty()) fail(lidar_dir.string(), "no LiDAR sweeps (<timestamp>.feather)");

  const fs::path cameras_dir = log_dir / "sensors" / "cameras";
  std::error_code ec;
  if (fs::is_directory(cameras_dir, ec)) {
    for (const auto& entry : fs::directory_iterator(cameras_dir)) {
      if (!entry.is_directory()) continue;
      const std::string camera = entry.path().filename().string();
      layout.cameras[camera] =
          list_timestamped(entry.path(), "sensors/cameras/" + camera, ".jpg", layout.warnings);
    }
  }
  return layout;
}

}  // namespace tbv
