#pragma once
// The AV2 vector map (`log_map_archive_*.json`): lane segments, pedestrian crossings and
// drivable areas in city coordinates, with the real quirks tolerated (unclosed drivable-area
// rings, successor/neighbour ids outside the file, incomplete predecessor lists rebuilt from
// successors, opposite-direction left neighbours).
#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "geometry/polyline.h"  // Polyline2, Polyline3 (moved there so geometry can use them)
#include "map/lane_mark.h"

namespace tbv {

struct LaneSegment {
  std::int64_t id = 0;
  bool is_intersection = false;
  LaneType lane_type = LaneType::Vehicle;
  Polyline3 left_boundary;  // in the direction of travel
  Polyline3 right_boundary;
  LaneMarkType left_mark = LaneMarkType::None;
  LaneMarkType right_mark = LaneMarkType::None;
  std::vector<std::int64_t> successors;
  std::vector<std::int64_t> predecessors;  // as in the file, plus the reversed successor links
  std::optional<std::int64_t> left_neighbor;
  std::optional<std::int64_t> right_neighbor;

  /// Right boundary in order, then the left boundary reversed, closed (first point repeated).
  Polyline2 polygon() const;
  /// Both boundaries resampled to n points by arc length and averaged pointwise.
  /// (If a boundary has a single vertex, av2's pivot rule: the midpoints between that vertex and
  /// each vertex of the other boundary, so the result has that boundary's vertex count.)
  Polyline3 centerline(int n = 10) const;
  /// The same on the xy of the boundaries (2-D arc length), as TbV's crosswalk insertion uses.
  Polyline2 centerline_xy(int n = 10) const;

  bool operator==(const LaneSegment& other) const;
};

struct PedestrianCrossing {
  std::int64_t id = 0;
  std::array<Eigen::Vector3d, 2> edge1;
  std::array<Eigen::Vector3d, 2> edge2;
  /// edge1[0], edge1[1], edge2[1], edge2[0] (open ring: 4 vertices).
  Polyline2 polygon() const;
  bool operator==(const PedestrianCrossing& other) const;
};

struct DrivableArea {
  std::int64_t id = 0;
  Polyline3 boundary;  // open ring as in the file (first point not repeated)
  /// The boundary's xy (still open).
  Polyline2 polygon() const;
  bool operator==(const DrivableArea& other) const;
};

/// The order of the entity lists after parsing: by id (ascending, the default) or as the
/// file lists them (the order the reference iterates and draws in; rasterize.entity_order).
enum class EntityOrder : std::uint8_t { id, file };
EntityOrder parse_entity_order(const std::string& name, const std::string& where);
std::string_view to_string(EntityOrder order);

class VectorMap {
 public:
  /// Parses a map archive; throws tbv::Error(path or `where`, "...") on malformed JSON, missing
  /// keys, wrong types, an unknown lane-mark or lane-type string (naming the lane id), NaNs.
  static VectorMap load_file(const std::filesystem::path& path, EntityOrder order = EntityOrder::id);
  static VectorMap parse(const std::string& json_text, const std::string& where,
                         EntityOrder order = EntityOrder::id);
  /// Serialises in the AV2 archive schema (used by the simulator and by perturbation sidecars):
  /// Python json.dumps layout (", " and ": "), entities in vector order, shortest round-trip
  /// numbers, so parse(to_json_text(m)) == m for a map whose lists are sorted by id (parse sorts
  /// them). Throws tbv::Error for non-finite coordinates.
  std::string to_json_text() const;

  // Entities sorted by id (EntityOrder::id, for determinism whatever the file's key order) or
  // in the file's order (EntityOrder::file). A JSON object has no order of its own, so the file
  // order is the order of the keys in the text.
  std::vector<LaneSegment> lane_segments;
  std::vector<PedestrianCrossing> pedestrian_crossings;
  std::vector<DrivableArea> drivable_areas;

  const LaneSegment* find_lane(std::int64_t id) const;
  /// Rebuilds the id -> index lookup after lane_segments was edited.
  /// Throws tbv::Error on a duplicate lane id.
  void reindex();
  /// Merges the reversed successor links into every lane's predecessors (sorted, unique). parse()
  /// does this already.
  void rebuild_predecessors();

  /// Entity-wise equality (the lookup index is not compared).
  bool operator==(const VectorMap& other) const;

 private:
  std::map<std::int64_t, std::size_t> lane_index_;
};

}  // namespace tbv
