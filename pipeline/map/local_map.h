#pragma once
// The TbV local vector map (docs/method.md §5.1): the part of a log's vector map around one ego
// position that one output image renders and one perturbation edits. Built fresh per image.
//   lanes      every lane with at least one of the 50 arc-length samples (2-D, on xy) of either
//              boundary strictly within `lane_range_m` (l-inf) of the centre
//   crossings  ALL crossings of the map, each flagged `nearby` when one of the 50 samples of
//              either edge is strictly within `crossing_nearby_m` (l-inf)
// plus a uniform-grid spatial index (MapIndex) so per-frame selection is sub-linear.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <map>
#include <vector>

#include "map/vector_map.h"

namespace tbv {

/// A uniform grid over axis-aligned 2-D boxes: which boxes meet an l-inf square around a point.
class SpatialGrid {
 public:
  SpatialGrid() = default;
  /// `cell_size` in metres; grown automatically if the boxes span too many cells. Boxes with a
  /// non-finite or empty extent are never returned.
  explicit SpatialGrid(std::vector<Eigen::AlignedBox2d> boxes, double cell_size = 25.0);

  /// Indices (ascending) of the boxes that meet the OPEN square |p - centre|_inf < radius, i.e.
  /// every box that could hold a point strictly within `radius` of `centre`.
  std::vector<std::size_t> query(const Eigen::Vector2d& centre, double radius) const;
  std::size_t size() const { return boxes_.size(); }
  double cell_size() const { return cell_; }

 private:
  std::vector<Eigen::AlignedBox2d> boxes_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();
  double cell_ = 25.0;
  std::int64_t nx_ = 0, ny_ = 0;
  std::vector<std::vector<std::uint32_t>> cells_;  // row-major (y, x), box indices ascending
};

/// Spatial indexes over one VectorMap's entities (indices into its vectors as they were when
/// the index was built; rebuild after editing the map).
class MapIndex {
 public:
  MapIndex() = default;
  explicit MapIndex(const VectorMap& map, double cell_size = 25.0);
  /// Candidates (superset) for "within radius l-inf of centre": indices into map.lane_segments,
  /// map.pedestrian_crossings, map.drivable_areas (ascending).
  std::vector<std::size_t> lanes_near(const Eigen::Vector2d& centre, double radius) const {
    return lanes_.query(centre, radius);
  }
  std::vector<std::size_t> crossings_near(const Eigen::Vector2d& centre, double radius) const {
    return crossings_.query(centre, radius);
  }
  std::vector<std::size_t> areas_near(const Eigen::Vector2d& centre, double radius) const {
    return areas_.query(centre, radius);
  }
  std::size_t lane_count() const { return lanes_.size(); }
  std::size_t crossing_count() const { return crossings_.size(); }
  std::size_t area_count() const { return areas_.size(); }

 private:
  SpatialGrid lanes_, crossings_, areas_;
};

struct LocalMapOptions {
  double lane_range_m = 20.0;       // lanes: any boundary sample within this (l-inf, strict)
  double crossing_nearby_m = 15.0;  // crossings: `nearby` flag radius (= range - fringe)
  double fringe_m = 5.0;            // non-fringe = within lane_range_m - fringe_m
  int n_samples = 50;               // arc-length samples per boundary / edge
};

struct LocalLane {
  LaneSegment lane;
  bool render_left = true;  // false = the left marking is not drawn at all (delete marking)
  bool render_right = true;
};

struct LocalCrossing {
  PedestrianCrossing crossing;
  bool nearby = false;
};

enum class BoundarySide : std::uint8_t { Left, Right };

/// One side of one selected lane, as TbV's LocalLaneMarking.
struct LocalLaneMarking {
  LaneMarkType mark_type = LaneMarkType::None;
  std::int64_t lane_id = 0;
  BoundarySide side = BoundarySide::Left;
  Polyline3 polyline;
};

class LocalMap {
 public:
  /// Selects around `centre` (city xy). With an index built on `map`, only candidate entities
  /// are tested; the result is identical either way.
  static LocalMap build(const VectorMap& map, const Eigen::Vector2d& centre,
                        const LocalMapOptions& options = {}, const MapIndex* index = nullptr);

  const Eigen::Vector2d& centre() const { return centre_; }
  const LocalMapOptions& options() const { return options_; }

  std::vector<LocalLane> lanes;              // selected lanes, in map order (ids ascending)
  std::vector<LocalCrossing> crossings;      // every crossing of the map, in map order
  std::vector<DrivableArea> drivable_areas;  // areas whose bounding box meets the lane window

  /// Lookup among the selected lanes (call reindex() after adding or removing lanes).
  bool contains_lane(std::int64_t id) const { return find_lane(id) != nullptr; }
  const LocalLane* find_lane(std::int64_t id) const;
  LocalLane* find_lane(std::int64_t id);
  void reindex();

  /// A left and a right record per selected lane, in lane order (left first).
  std::vector<LocalLaneMarking> lane_markings() const;
  /// For each selected intersection lane: first right-boundary vertex -> first left-boundary vertex.
  std::vector<std::array<Eigen::Vector3d, 2>> stop_lines() const;
  /// Ids of selected lanes with a boundary sample within lane_range_m - fringe_m.
  std::vector<std::int64_t> nonfringe_lane_ids() const;
  /// Whether a marking's polyline has a sample within lane_range_m - fringe_m.
  bool is_nonfringe(const LocalLaneMarking& marking) const;
  /// Indices into `crossings` of the nearby ones.
  std::vector<std::size_t> nearby_crossing_indices() const;

 private:
  Eigen::Vector2d centre_ = Eigen::Vector2d::Zero();
  LocalMapOptions options_;
  std::map<std::int64_t, std::size_t> lane_index_;
};

/// The xy bounding box of a polyline (empty box for an empty polyline).
Eigen::AlignedBox2d bounding_box(const Polyline3& polyline);
/// Whether a box meets the open square |p - centre|_inf < radius.
bool box_meets_open_square(const Eigen::AlignedBox2d& box, const Eigen::Vector2d& centre, double radius);

/// The TbV lane test: a sample of either boundary strictly within `radius` (l-inf) of `centre`.
bool lane_is_near(const LaneSegment& lane, const Eigen::Vector2d& centre, double radius, int n_samples = 50);
/// The crossing test: a sample of either edge strictly within `radius` (l-inf).
bool crossing_is_near(const PedestrianCrossing& crossing, const Eigen::Vector2d& centre, double radius,
                      int n_samples = 50);

}  // namespace tbv
