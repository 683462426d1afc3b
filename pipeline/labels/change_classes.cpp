#include "labels/change_classes.h"

#include <array>

namespace tbv {

namespace {

constexpr std::array<std::string_view, kChangeCategoryCount> kCategoryNames = {
    "no_change",
    "crosswalk_deletion",
    "crosswalk_addition",
    "lane_geometry",
    "crosswalk_deletion_and_lane_geometry",
    "crosswalk_addition_and_lane_geometry",
    "crosswalk_deletion_and_addition",
    "crosswalk_deletion_addition_and_lane_geometry",
};

}  // namespace

std::optional<MapChangeClass> map_change_class_from_index(int index) {
  if (index < 0 || index >= kMapChangeClassCount) return std::nullopt;
  return static_cast<MapChangeClass>(index);
}

std::string_view map_change_class_name(MapChangeClass c) {
  return to_string(c);
}

std::optional<MapChangeClass> map_change_class_from_name(std::string_view name) {
  return parse_change_type(name);
}

std::string_view world_change_type_name(WorldChangeType t) {
  switch (t) {
    case WorldChangeType::insert_crosswalk: return "insert_crosswalk";
    case WorldChangeType::delete_crosswalk: return "delete_crosswalk";
    case WorldChangeType::lane_geometry_change: return "lane_geometry_change";
  }
  return "unknown";
}

MapChangeClass map_side_class(WorldChangeType t) {
  switch (t) {
    case WorldChangeType::insert_crosswalk: return ChangeType::DeleteCrosswalk;
    case WorldChangeType::delete_crosswalk: return ChangeType::InsertCrosswalk;
    case WorldChangeType::lane_geometry_change: return ChangeType::ChangeLaneMarkingColor;
  }
  return ChangeType::NoChange;
}

ChangeCategory category_from_flags(bool deletion, bool addition, bool lane) {
  if (deletion && addition) {
    return lane ? ChangeCategory::crosswalk_deletion_addition_and_lane_geometry
                : ChangeCategory::crosswalk_deletion_and_addition;
  }
  if (deletion)
    return lane ? ChangeCategory::crosswalk_deletion_and_lane_geometry : ChangeCategory::crosswalk_deletion;
  if (addition)
    return lane ? ChangeCategory::crosswalk_addition_and_lane_geometry : ChangeCategory::crosswalk_addition;
  return lane ? ChangeCategory::lane_geometry : ChangeCategory::no_change;
}

std::string_view change_category_name(ChangeCategory c) {
  return kCategoryNames.at(static_cast<std::size_t>(c));
}

}  // namespace tbv
