#pragma once
// The hand-made annotations of real map changes (tbv_val_split_annotations.json, docs/method.md
// §9.1): a JSON list of {log_id, events: [...]}, one record per log.
//
// Known quirks that are tolerated (docs/stages/labels.md):
//  * per-point GPS key spelled "GPS Coords", "GPS Coordinates" or missing (GPS is never used
//    for geometry, only counted);
//  * free-text keys ("_comment" or "comment", "google_maps_url", "description", "note");
//  * previous_type / new_type present, absent, or empty strings (empty is read as absent);
//  * events without usable geometry are KEPT, flagged (has_geometry == false, never in range)
//    and reported in AnnotationSet::warnings.
// Structural errors (not JSON, wrong types, unknown supercategory/change_type, duplicate log
// ids) throw tbv::Error(path, "entry 12 (log X): ...").
#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/polyline.h"
#include "labels/change_classes.h"

namespace tbv {

/// Which key carried a lane point's GPS position.
enum class GpsKeySpelling { gps_coords, gps_coordinates, missing };

/// One waypoint of a lane-geometry change.
struct LaneChangePoint {
  Eigen::Vector2d city_xy = Eigen::Vector2d::Zero();  // "City Coords", metres
  std::string type;                                   // "start", "middle", "end" (as written)
  GpsKeySpelling gps_key = GpsKeySpelling::missing;
};

struct ChangeEvent {
  std::size_t index_in_log = 0;  // position in the log's "events" list (annotation order)
  WorldChangeType world_type = WorldChangeType::lane_geometry_change;
  MapChangeClass map_class = ChangeType::ChangeLaneMarkingColor;  // map_side_class(world_type)
  /// Crosswalks: the polygon vertices as written (open ring, usually 4).
  Polyline2 polygon;
  /// Lane changes: the waypoints (points without "City Coords" are dropped with a warning).
  std::vector<LaneChangePoint> endpoints;
  /// Crosswalks: the "City Coords" reference point (the crossing's centre), when given.
  std::optional<Eigen::Vector2d> reference_xy;
  /// Every GPS position the event carries ([lat, lon] under "GPS Coords" or "GPS Coordinates",
  /// on the event or its lane points). Never used for geometry; only to guess a log's city.
  std::vector<Eigen::Vector2d> gps_lat_lon;
  /// Lane changes only; nullopt when absent or empty.
  std::optional<std::string> previous_type;
  std::optional<std::string> new_type;
  /// False when the geometry is missing or too short (crosswalk < 3 vertices, lane < 2 points):
  /// such an event is never in range or visible, but it still counts for the log's category.
  bool has_geometry = false;

  bool is_crosswalk() const { return world_type != WorldChangeType::lane_geometry_change; }
  /// The lane waypoints as a polyline (empty for crosswalks).
  Polyline2 lane_polyline() const;
  /// Where the event is, as points: a crosswalk's reference point (else its vertex mean), a lane
  /// change's waypoints. Empty when the event gives none.
  std::vector<Eigen::Vector2d> location_points() const;
};

struct AnnotatedLog {
  std::string log_id;
  std::string comment;  // "_comment" or "comment", empty if neither
  std::vector<ChangeEvent> events;
};

struct AnnotationSet {
  std::vector<AnnotatedLog> logs;  // file order
  /// Human-readable notes about tolerated problems ("entry 3 (log X): event 1: ...").
  std::vector<std::string> warnings;

  /// The record of a log, nullptr when the log is not annotated.
  const AnnotatedLog* find(std::string_view log_id) const;
  std::size_t event_count() const;
};

/// Parses annotation JSON text; `where` names the source in errors and warnings.
AnnotationSet parse_annotations(std::string_view json_text, const std::string& where);
/// Reads and parses a file; errors name the path.
AnnotationSet load_annotations(const std::filesystem::path& path);

/// World-side category of a whole log, from all its events (geometry or not).
ChangeCategory log_category(const AnnotatedLog& log);

/// Number of lane waypoints using each GPS key spelling, over the whole set:
/// [gps_coords, gps_coordinates, missing].
std::array<std::size_t, 3> gps_key_counts(const AnnotationSet& set);

}  // namespace tbv
