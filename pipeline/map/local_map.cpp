#include "map/local_map.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "geometry/polyline.h"

namespace tbv {

namespace {

// Keeps a grid over a map with wild coordinates (or a fuzzed one) to a bounded size.
constexpr double kMaxCells = 1 << 20;

bool usable(const Eigen::AlignedBox2d& box) {
  return !box.isEmpty() && box.min().allFinite() && box.max().allFinite();
}

Eigen::AlignedBox2d lane_box(const LaneSegment& lane) {
  Eigen::AlignedBox2d box = bounding_box(lane.left_boundary);
  box.extend(bounding_box(lane.right_boundary));
  return box;
}

Eigen::AlignedBox2d crossing_box(const PedestrianCrossing& crossing) {
  Eigen::AlignedBox2d box;
  for (const auto& p : crossing.edge1) box.extend(Eigen::Vector2d(p.x(), p.y()));
  for (const auto& p : crossing.edge2) box.extend(Eigen::Vector2d(p.x(), p.y()));
  return box;
}

template <typename Entity, typename BoxOf>
std::vector<Eigen::AlignedBox2d> boxes_of(const std::vector<Entity>& entities, BoxOf box_of) {
  std::vector<Eigen::AlignedBox2d> boxes;
  boxes.reserve(entities.size());
  for (const auto& e : entities) boxes.push_back(box_of(e));
  return boxes;
}

std::vector<std::size_t> all_indices(std::size_t n) {
  std::vector<std::size_t> out(n);
  for (std::size_t i = 0; i < n; ++i) out[i] = i;
  return out;
}

}  // namespace

Eigen::AlignedBox2d bounding_box(const Polyline3& polyline) {
  Eigen::AlignedBox2d box;  // default-constructed = empty
  for (const auto& p : polyline) box.extend(Eigen::Vector2d(p.x(), p.y()));
  return box;
}

bool box_meets_open_square(const Eigen::AlignedBox2d& box, const Eigen::Vector2d& centre, double radius) {
  if (!usable(box) || !(radius > 0.0)) return false;
  const Eigen::Vector2d lo = centre.array() - radius;
  const Eigen::Vector2d hi = centre.array() + radius;
  return box.min().x() < hi.x() && box.max().x() > lo.x() && box.min().y() < hi.y() && box.max().y() > lo.y();
}

// --- SpatialGrid ---

SpatialGrid::SpatialGrid(std::vector<Eigen::AlignedBox2d> boxes, double cell_size)
    : boxes_(std::move(boxes)), cell_(cell_size > 0.0 && std::isfinite(cell_size) ? cell_size : 25.0) {
  Eigen::AlignedBox2d bounds;
  for (const auto& box : boxes_)
    if (usable(box)) bounds.extend(box);
  if (!usable(bounds)) return;
  origin_ = bounds.min();
  const Eigen::Vector2d extent = bounds.sizes();
  while ((extent.x() / cell_ + 1.0) * (extent.y() / cell_ + 1.0) > kMaxCells) cell_ *= 2.0;
  nx_ = static_cast<std::int64_t>(extent.x() / cell_) + 1;
  ny_ = static_cast<std::int64_t>(extent.y() / cell_) + 1;
  cells_.resize(static_cast<std::size_t>(nx_ * ny_));
  const auto cell_of = [this](double v, double origin, std::int64_t n) {
    return std::clamp(static_cast<std::int64_t>(std::floor((v - origin) / cell_)), std::int64_t{0}, n - 1);
  };
  for (std::size_t i = 0; i < boxes_.size(); ++i) {
    const auto& box = boxes_[i];
    if (!usable(box)) continue;
    const std::int64_t x0 = cell_of(box.min().x(), origin_.x(), nx_),
                       x1 = cell_of(box.max().x(), origin_.x(), nx_);
    const std::int64_t y0 = cell_of(box.min().y(), origin_.y(), ny_),
                       y1 = cell_of(box.max().y(), origin_.y(), ny_);
    for (std::int64_t y = y0; y <= y1; ++y)
      for (std::int64_t x = x0; x <= x1; ++x)
        cells_[static_cast<std::size_t>(y * nx_ + x)].push_back(static_cast<std::uint32_t>(i));
  }
}

std::vector<std::size_t> SpatialGrid::query(const Eigen::Vector2d& centre, double radius) const {
  std::vector<std::size_t> hits;
  if (cells_.empty() || !(radius > 0.0) || !centre.allFinite()) return hits;
  // Cell range of the square, computed in double and clamped before converting (radius may be
  // huge or infinite).
  const auto cell_range = [this](double lo, double hi, double origin, std::int64_t n) {
    const double a = std::clamp(std::floor((lo - origin) / cell_), 0.0, static_cast<double>(n - 1));
    const double b = std::clamp(std::floor((hi - origin) / cell_), 0.0, static_cast<double>(n - 1));
    return std::pair{static_cast<std::int64_t>(a), static_cast<std::int64_t>(b)};
  };
  const auto [x0, x1] = cell_range(centre.x() - radius, centre.x() + radius, origin_.x(), nx_);
  const auto [y0, y1] = cell_range(centre.y() - radius, centre.y() + radius, origin_.y(), ny_);
  for (std::int64_t y = y0; y <= y1; ++y)
    for (std::int64_t x = x0; x <= x1; ++x)
      for (std::uint32_t i : cells_[static_cast<std::size_t>(y * nx_ + x)])
        if (box_meets_open_square(boxes_[i], centre, radius)) hits.push_back(i);
  std::sort(hits.begin(), hits.end());
  hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
  return hits;
}

// --- MapIndex ---

MapIndex::MapIndex(const VectorMap& map, double cell_size)
    : lanes_(boxes_of(map.lane_segments, lane_box), cell_size),
      crossings_(boxes_of(map.pedestrian_crossings, crossing_box), cell_size),
      areas_(boxes_of(map.drivable_areas, [](const DrivableArea& a) { return bounding_box(a.boundary); }),
             cell_size) {}

// --- nearby tests ---

bool lane_is_near(const LaneSegment& lane, const Eigen::Vector2d& centre, double radius, int n_samples) {
  return any_sample_within_linf(lane.left_boundary, centre, radius, n_samples) ||
         any_sample_within_linf(lane.right_boundary, centre, radius, n_samples);
}

bool crossing_is_near(const PedestrianCrossing& crossing, const Eigen::Vector2d& centre, double radius,
                      int n_samples) {
  const Polyline3 edge1(crossing.edge1.begin(), crossing.edge1.end());
  const Polyline3 edge2(crossing.edge2.begin(), crossing.edge2.end());
  return any_sample_within_linf(edge1, centre, radius, n_samples) ||
         any_sample_within_linf(edge2, centre, radius, n_samples);
}

// --- LocalMap ---

LocalMap LocalMap::build(const VectorMap& map, const Eigen::Vector2d& centre, const LocalMapOptions& options,
                         const MapIndex* index) {
  if (index != nullptr && (index->lane_count() != map.lane_segments.size() ||
                           index->crossing_count() != map.pedestrian_crossings.size() ||
                           index->area_count() != map.drivable_areas.size()))
    fail("LocalMap", "the spatial index was built for a different map");
  LocalMap local;
  local.centre_ = centre;
  local.options_ = options;
  const double range = options.lane_range_m;

  const std::vector<std::size_t> lane_candidates =
      index != nullptr ? index->lanes_near(centre, range) : all_indices(map.lane_segments.size());
  for (std::size_t i : lane_candidates) {
    const LaneSegment& lane = map.lane_segments[i];
    if (lane_is_near(lane, centre, range, options.n_samples)) local.lanes.push_back(LocalLane{lane});
  }

  local.crossings.reserve(map.pedestrian_crossings.size());
  for (const auto& crossing : map.pedestrian_crossings)
    local.crossings.push_back(LocalCrossing{crossing, false});
  const std::vector<std::size_t> crossing_candidates =
      index != nullptr ? index->crossings_near(centre, options.crossing_nearby_m)
                       : all_indices(map.pedestrian_crossings.size());
  for (std::size_t i : crossing_candidates)
    local.crossings[i].nearby =
        crossing_is_near(map.pedestrian_crossings[i], centre, options.crossing_nearby_m, options.n_samples);

  const std::vector<std::size_t> area_candidates =
      index != nullptr ? index->areas_near(centre, range) : all_indices(map.drivable_areas.size());
  for (std::size_t i : area_candidates)
    if (box_meets_open_square(bounding_box(map.drivable_areas[i].boundary), centre, range))
      local.drivable_areas.push_back(map.drivable_areas[i]);

  local.reindex();
  return local;
}

void LocalMap::reindex() {
  lane_index_.clear();
  for (std::size_t i = 0; i < lanes.size(); ++i)
    if (!lane_index_.emplace(lanes[i].lane.id, i).second)
      fail("LocalMap", "duplicate lane id {}", lanes[i].lane.id);
}

const LocalLane* LocalMap::find_lane(std::int64_t id) const {
  const auto it = lane_index_.find(id);
  if (it != lane_index_.end() && it->second < lanes.size() && lanes[it->second].lane.id == id)
    return &lanes[it->second];
  if (lane_index_.size() == lanes.size() && it == lane_index_.end()) return nullptr;
  for (const auto& lane : lanes)  // stale index: never answer wrongly
    if (lane.lane.id == id) return &lane;
  return nullptr;
}

LocalLane* LocalMap::find_lane(std::int64_t id) {
  return const_cast<LocalLane*>(static_cast<const LocalMap*>(this)->find_lane(id));
}

std::vector<LocalLaneMarking> LocalMap::lane_markings() const {
  std::vector<LocalLaneMarking> markings;
  markings.reserve(2 * lanes.size());
  for (const auto& local : lanes) {
    const LaneSegment& lane = local.lane;
    markings.push_back({lane.left_mark, lane.id, BoundarySide::Left, lane.left_boundary});
    markings.push_back({lane.right_mark, lane.id, BoundarySide::Right, lane.right_boundary});
  }
  return markings;
}

std::vector<std::array<Eigen::Vector3d, 2>> LocalMap::stop_lines() const {
  std::vector<std::array<Eigen::Vector3d, 2>> lines;
  for (const auto& local : lanes) {
    const LaneSegment& lane = local.lane;
    if (lane.is_intersection && !lane.right_boundary.empty() && !lane.left_boundary.empty())
      lines.push_back({lane.right_boundary.front(), lane.left_boundary.front()});
  }
  return lines;
}

std::vector<std::int64_t> LocalMap::nonfringe_lane_ids() const {
  std::vector<std::int64_t> ids;
  const double radius = options_.lane_range_m - options_.fringe_m;
  for (const auto& local : lanes)
    if (lane_is_near(local.lane, centre_, radius, options_.n_samples)) ids.push_back(local.lane.id);
  return ids;
}

bool LocalMap::is_nonfringe(const LocalLaneMarking& marking) const {
  return any_sample_within_linf(marking.polyline, centre_, options_.lane_range_m - options_.fringe_m,
                                options_.n_samples);
}

std::vector<std::size_t> LocalMap::nearby_crossing_indices() const {
  std::vector<std::size_t> out;
  for (std::size_t i = 0; i < crossings.size(); ++i)
    if (crossings[i].nearby) out.push_back(i);
  return out;
}

}  // namespace tbv
