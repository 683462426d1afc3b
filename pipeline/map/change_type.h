#pragma once
// The TbV variants of a frame: the true map and the six synthetic changes, with the class
// indices of the reference's dataset loader (docs/method.md §8.2).
#include <array>
#include <optional>
#include <string_view>

namespace tbv {

enum class ChangeType : int {
  NoChange = 0,
  DeleteCrosswalk = 1,
  InsertCrosswalk = 2,
  ChangeLaneMarkingColor = 3,
  DeleteLaneMarking = 4,
  AddBikeLane = 5,
  ChangeLaneBoundaryDashSolid = 6,
};

inline constexpr std::array<ChangeType, 7> kAllVariants = {ChangeType::NoChange,
                                                           ChangeType::DeleteCrosswalk,
                                                           ChangeType::InsertCrosswalk,
                                                           ChangeType::ChangeLaneMarkingColor,
                                                           ChangeType::DeleteLaneMarking,
                                                           ChangeType::AddBikeLane,
                                                           ChangeType::ChangeLaneBoundaryDashSolid};

/// "no_change", "delete_crosswalk", ... (the reference's folder names).
std::string_view to_string(ChangeType type);
std::optional<ChangeType> parse_change_type(std::string_view text);
inline int class_index(ChangeType type) {
  return static_cast<int>(type);
}

}  // namespace tbv
