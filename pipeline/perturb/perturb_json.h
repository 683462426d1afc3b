#pragma once
// JSON records of map entities for the perturbation sidecars (city coordinates, metres).
#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "map/local_map.h"
#include "map/vector_map.h"

namespace tbv {

nlohmann::json polyline_json(const Polyline3& polyline);
nlohmann::json lane_json(const LaneSegment& lane);
nlohmann::json crosswalk_json(const PedestrianCrossing& crossing);
/// [xmin, ymin, xmax, ymax], or null for an empty box.
nlohmann::json box_json(const Eigen::AlignedBox2d& box);

/// Grows `box` by every vertex's xy.
void extend_box(Eigen::AlignedBox2d& box, const Polyline3& polyline);
void extend_box(Eigen::AlignedBox2d& box, const Polyline2& polyline);

}  // namespace tbv
