#pragma once
// The change classes of TbV, on both sides of the duality (docs/method.md §8.2, §9.1).
//
// World side: what changed in the real world, as the annotators wrote it ("new crosswalk paint"
// is a world-side insert_crosswalk). Map side: what is wrong with the (stale) map relative to the
// world, which is what the synthetic negatives and the class indices describe. A crosswalk the
// world gained is one the map lacks, so world insert_crosswalk <-> map delete_crosswalk.
#include <optional>
#include <string_view>

#include "map/change_type.h"

namespace tbv {

/// Map-side classes: the one ChangeType of map/change_type.h (class indices of the reference's
/// tbv/training/mcd_dataset.py).
using MapChangeClass = ChangeType;
inline constexpr int kMapChangeClassCount = static_cast<int>(kChangeTypeCount);

/// World-side change types as they appear in the annotation file.
enum class WorldChangeType {
  insert_crosswalk,      // the world gained a crosswalk
  delete_crosswalk,      // the world lost a crosswalk
  lane_geometry_change,  // lane markings moved, appeared, vanished or changed type
};

/// The class for an index 0..kMapChangeClassCount - 1, nullopt otherwise.
std::optional<MapChangeClass> map_change_class_from_index(int index);
std::string_view map_change_class_name(MapChangeClass c);
std::optional<MapChangeClass> map_change_class_from_name(std::string_view name);

std::string_view world_change_type_name(WorldChangeType t);

/// The duality of §9.1: world insert_crosswalk -> map delete_crosswalk, world delete_crosswalk
/// -> map insert_crosswalk, and every lane change -> change_lane_marking_color (the reference
/// collapses all lane changes into that one class, §10 item 16; the fine-grained
/// previous/new marking types are kept on the event for users).
MapChangeClass map_side_class(WorldChangeType t);

/// Table-1 categories of the paper, named from the MAP's side as the paper's counts and the
/// reference's tally do (docs/stages/labels.md, "Categories"): crosswalk_deletion = the map
/// lacks a crosswalk the world has (map-side class delete_crosswalk, an annotated world-side
/// insert_crosswalk); crosswalk_addition = the map draws a crosswalk the world lost. The
/// category is the combination of three flags: map-side crosswalk deletion present, map-side
/// crosswalk addition present, lane change present. The two combinations with both crosswalk
/// kinds are not in Table 1 but occur in the data (one val log has deletion + addition + lane),
/// so they get their own values rather than being forced into one of the five.
enum class ChangeCategory {
  no_change,
  crosswalk_deletion,
  crosswalk_addition,
  lane_geometry,
  crosswalk_deletion_and_lane_geometry,
  crosswalk_addition_and_lane_geometry,
  crosswalk_deletion_and_addition,
  crosswalk_deletion_addition_and_lane_geometry,
};
inline constexpr int kChangeCategoryCount = 8;

ChangeCategory category_from_flags(bool map_crosswalk_deletion, bool map_crosswalk_addition,
                                   bool lane_geometry);
std::string_view change_category_name(ChangeCategory c);

}  // namespace tbv
