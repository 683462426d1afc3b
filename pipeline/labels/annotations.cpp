#include "labels/annotations.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <set>

#include "core/error.h"
#include "core/files.h"

namespace tbv {

namespace {

using nlohmann::json;

// Where a problem sits, for messages like "entry 12 (log X): event 3: polygon vertex 2: ...".
struct Place {
  const std::string& where;
  std::string prefix;

  [[noreturn]] void fail(const std::string& problem) const { throw Error(where, prefix + problem); }
};

Eigen::Vector2d read_xy(const json& value, const Place& place, const std::string& what) {
  if (!value.is_array() || value.size() != 2 || !value[0].is_number() || !value[1].is_number())
    place.fail(what + " must be a list of two numbers");
  const Eigen::Vector2d xy(value[0].get<double>(), value[1].get<double>());
  if (!std::isfinite(xy.x()) || !std::isfinite(xy.y())) place.fail(what + " is not finite");
  return xy;
}

// A free-text or marking-type field: absent, null or "" -> nullopt; any other non-string is an error.
std::optional<std::string> optional_text(const json& object, const char* key, const Place& place) {
  const auto it = object.find(key);
  if (it == object.end() || it->is_null()) return std::nullopt;
  if (!it->is_string()) place.fail(std::string("'") + key + "' must be a string");
  std::string text = it->get<std::string>();
  if (text.empty()) return std::nullopt;
  return text;
}

std::string required_string(const json& object, const char* key, const Place& place) {
  const auto it = object.find(key);
  if (it == object.end()) place.fail(std::string("'") + key + "' is missing");
  if (!it->is_string()) place.fail(std::string("'") + key + "' must be a string");
  return it->get<std::string>();
}

// The supercategory, inferred from change_type (with a warning) when it is missing.
WorldChangeType event_type(const json& event, const Place& place, std::vector<std::string>& warnings) {
  const std::string change_type = required_string(event, "change_type", place);
  std::string supercategory;
  if (event.contains("supercategory")) {
    supercategory = required_string(event, "supercategory", place);
  } else {
    supercategory = change_type == "lane_geometry_change" ? "lane_geometry_change" : "crosswalk_change";
    warnings.push_back(place.where + ": " + place.prefix + "no 'supercategory'; taken as '" + supercategory +
                       "' from change_type");
  }
  if (supercategory == "crosswalk_change") {
    if (change_type == "insert_crosswalk") return WorldChangeType::insert_crosswalk;
    if (change_type == "delete_crosswalk") return WorldChangeType::delete_crosswalk;
    place.fail("crosswalk change_type '" + change_type +
               "' is neither insert_crosswalk nor delete_crosswalk");
  }
  if (supercategory == "lane_geometry_change") {
    if (change_type != "lane_geometry_change")
      warnings.push_back(place.where + ": " + place.prefix + "lane change with change_type '" + change_type +
                         "'; scored as a lane geometry change");
    return WorldChangeType::lane_geometry_change;
  }
  place.fail("unknown supercategory '" + supercategory + "'");
}

void read_crosswalk_geometry(const json& event, ChangeEvent& out, const Place& place) {
  const auto it = event.find("polygon");
  if (it == event.end() || it->is_null()) return;
  if (!it->is_array()) place.fail("'polygon' must be a list of [x, y] vertices");
  for (std::size_t i = 0; i < it->size(); ++i)
    out.polygon.push_back(read_xy((*it)[i], place, "polygon vertex " + std::to_string(i)));
  out.has_geometry = out.polygon.size() >= 3;
}

// A point that is only used to locate an event (not as geometry): absent or malformed -> nullopt.
std::optional<Eigen::Vector2d> optional_xy(const json& object, const char* key) {
  const auto it = object.find(key);
  if (it == object.end() || !it->is_array() || it->size() != 2 || !(*it)[0].is_number() ||
      !(*it)[1].is_number())
    return std::nullopt;
  const Eigen::Vector2d xy((*it)[0].get<double>(), (*it)[1].get<double>());
  if (!std::isfinite(xy.x()) || !std::isfinite(xy.y())) return std::nullopt;
  return xy;
}

// A GPS position under either spelling; malformed values are ignored (GPS is never geometry).
void collect_gps(const json& object, std::vector<Eigen::Vector2d>& out) {
  for (const char* key : {"GPS Coords", "GPS Coordinates"}) {
    if (const auto lat_lon = optional_xy(object, key)) {
      out.push_back(*lat_lon);
      return;
    }
  }
}

GpsKeySpelling gps_spelling(const json& point) {
  if (point.contains("GPS Coords")) return GpsKeySpelling::gps_coords;
  if (point.contains("GPS Coordinates")) return GpsKeySpelling::gps_coordinates;
  return GpsKeySpelling::missing;
}

void read_lane_geometry(const json& event, ChangeEvent& out, const Place& place,
                        std::vector<std::string>& warnings) {
  out.previous_type = optional_text(event, "previous_type", place);
  out.new_type = optional_text(event, "new_type", place);
  const auto it = event.find("change_endpoints");
  if (it == event.end() || it->is_null()) return;
  if (!it->is_array()) place.fail("'change_endpoints' must be a list of points");
  for (std::size_t i = 0; i < it->size(); ++i) {
    const json& point = (*it)[i];
    const Place point_place{place.where, place.prefix + "change_endpoints[" + std::to_string(i) + "]: "};
    if (!point.is_object()) point_place.fail("must be an object");
    const auto xy = point.find("City Coords");
    if (xy == point.end() || xy->is_null()) {
      warnings.push_back(place.where + ": " + point_place.prefix + "no 'City Coords'; point dropped");
      continue;
    }
    LaneChangePoint waypoint;
    waypoint.city_xy = read_xy(*xy, point_place, "'City Coords'");
    waypoint.type = optional_text(point, "type", point_place).value_or("");
    waypoint.gps_key = gps_spelling(point);
    collect_gps(point, out.gps_lat_lon);
    out.endpoints.push_back(std::move(waypoint));
  }
  out.has_geometry = out.endpoints.size() >= 2;
}

ChangeEvent read_event(const json& event, std::size_t index, const Place& log_place,
                       std::vector<std::string>& warnings) {
  const Place place{log_place.where, log_place.prefix + "event " + std::to_string(index) + ": "};
  if (!event.is_object()) place.fail("must be an object");
  ChangeEvent out;
  out.index_in_log = index;
  out.world_type = event_type(event, place, warnings);
  out.map_class = map_side_class(out.world_type);
  collect_gps(event, out.gps_lat_lon);
  if (out.is_crosswalk()) {
    read_crosswalk_geometry(event, out, place);
    out.reference_xy = optional_xy(event, "City Coords");
  } else {
    read_lane_geometry(event, out, place, warnings);
  }
  if (!out.has_geometry)
    warnings.push_back(place.where + ": " + place.prefix +
                       "no usable geometry; kept for the log's category but never in range");
  return out;
}

AnnotatedLog read_entry(const json& entry, std::size_t index, const std::string& where,
                        std::vector<std::string>& warnings) {
  const Place entry_place{where, "entry " + std::to_string(index) + ": "};
  if (!entry.is_object()) entry_place.fail("must be an object");
  AnnotatedLog log;
  log.log_id = required_string(entry, "log_id", entry_place);
  if (log.log_id.empty()) entry_place.fail("'log_id' is empty");
  const Place place{where, "entry " + std::to_string(index) + " (log " + log.log_id + "): "};
  for (const char* key : {"_comment", "comment"}) {
    const auto it = entry.find(key);
    if (it != entry.end() && it->is_string() && log.comment.empty()) log.comment = it->get<std::string>();
  }
  const auto events = entry.find("events");
  if (events == entry.end()) place.fail("'events' is missing (use [] for a log without changes)");
  if (!events->is_array()) place.fail("'events' must be a list");
  for (std::size_t i = 0; i < events->size(); ++i)
    log.events.push_back(read_event((*events)[i], i, place, warnings));
  return log;
}

}  // namespace

Polyline2 ChangeEvent::lane_polyline() const {
  Polyline2 polyline;
  polyline.reserve(endpoints.size());
  for (const auto& point : endpoints) polyline.push_back(point.city_xy);
  return polyline;
}

std::vector<Eigen::Vector2d> ChangeEvent::location_points() const {
  if (!is_crosswalk()) return lane_polyline();
  if (reference_xy) return {*reference_xy};
  if (polygon.empty()) return {};
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& vertex : polygon) sum += vertex;
  return {sum / static_cast<double>(polygon.size())};
}

const AnnotatedLog* AnnotationSet::find(std::string_view log_id) const {
  for (const auto& log : logs)
    if (log.log_id == log_id) return &log;
  return nullptr;
}

std::size_t AnnotationSet::event_count() const {
  std::size_t n = 0;
  for (const auto& log : logs) n += log.events.size();
  return n;
}

AnnotationSet parse_annotations(std::string_view json_text, const std::string& where) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {
    fail(where, "not valid JSON: {}", e.what());
  }
  if (!root.is_array()) fail(where, "the annotations must be a JSON list of {{log_id, events}} records");
  AnnotationSet set;
  std::set<std::string> seen;
  for (std::size_t i = 0; i < root.size(); ++i) {
    AnnotatedLog log = read_entry(root[i], i, where, set.warnings);
    if (!seen.insert(log.log_id).second) fail(where, "entry {} (log {}): duplicate log_id", i, log.log_id);
    set.logs.push_back(std::move(log));
  }
  return set;
}

AnnotationSet load_annotations(const std::filesystem::path& path) {
  return parse_annotations(read_file(path), path.string());
}

ChangeCategory log_category(const AnnotatedLog& log) {
  bool deletion = false, addition = false, lane = false;
  for (const auto& event : log.events) {
    // Map side (change_classes.h): a crosswalk the world gained is one the map has deleted.
    deletion |= event.map_class == ChangeType::DeleteCrosswalk;
    addition |= event.map_class == ChangeType::InsertCrosswalk;
    lane |= event.world_type == WorldChangeType::lane_geometry_change;
  }
  return category_from_flags(deletion, addition, lane);
}

std::array<std::size_t, 3> gps_key_counts(const AnnotationSet& set) {
  std::array<std::size_t, 3> counts{};
  for (const auto& log : set.logs)
    for (const auto& event : log.events)
      for (const auto& point : event.endpoints) ++counts[static_cast<std::size_t>(point.gps_key)];
  return counts;
}

}  // namespace tbv
