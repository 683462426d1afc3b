#include "perturb/perturb_json.h"

#include <string>

namespace tbv {

using nlohmann::json;

json polyline_json(const Polyline3& polyline) {
  json out = json::array();
  for (const auto& p : polyline) out.push_back({p.x(), p.y(), p.z()});
  return out;
}

namespace {

json optional_id(const std::optional<std::int64_t>& id) {
  return id ? json(*id) : json(nullptr);
}

}  // namespace

json lane_json(const LaneSegment& lane) {
  return {{"kind", "lane"},
          {"id", lane.id},
          {"lane_type", std::string(to_string(lane.lane_type))},
          {"is_intersection", lane.is_intersection},
          {"left_mark", std::string(to_string(lane.left_mark))},
          {"right_mark", std::string(to_string(lane.right_mark))},
          {"left_neighbor", optional_id(lane.left_neighbor)},
          {"right_neighbor", optional_id(lane.right_neighbor)},
          {"successors", lane.successors},
          {"left_boundary", polyline_json(lane.left_boundary)},
          {"right_boundary", polyline_json(lane.right_boundary)}};
}

json crosswalk_json(const PedestrianCrossing& crossing) {
  return {{"kind", "crosswalk"},
          {"id", crossing.id},
          {"edge1", polyline_json({crossing.edge1[0], crossing.edge1[1]})},
          {"edge2", polyline_json({crossing.edge2[0], crossing.edge2[1]})}};
}

json box_json(const Eigen::AlignedBox2d& box) {
  if (box.isEmpty()) return nullptr;
  return {box.min().x(), box.min().y(), box.max().x(), box.max().y()};
}

void extend_box(Eigen::AlignedBox2d& box, const Polyline3& polyline) {
  for (const auto& p : polyline) box.extend(Eigen::Vector2d(p.head<2>()));
}

void extend_box(Eigen::AlignedBox2d& box, const Polyline2& polyline) {
  for (const auto& p : polyline) box.extend(p);
}

}  // namespace tbv
