#include "map/change_type.h"

namespace tbv {

std::string_view to_string(ChangeType type) {
  switch (type) {
    case ChangeType::NoChange: return "no_change";
    case ChangeType::DeleteCrosswalk: return "delete_crosswalk";
    case ChangeType::InsertCrosswalk: return "insert_crosswalk";
    case ChangeType::ChangeLaneMarkingColor: return "change_lane_marking_color";
    case ChangeType::DeleteLaneMarking: return "delete_lane_marking";
    case ChangeType::AddBikeLane: return "add_bike_lane";
    case ChangeType::ChangeLaneBoundaryDashSolid: return "change_lane_boundary_dash_solid";
  }
  return "unknown";
}

std::optional<ChangeType> parse_change_type(std::string_view text) {
  for (ChangeType type : kAllVariants)
    if (to_string(type) == text) return type;
  return std::nullopt;
}

}  // namespace tbv
