#pragma once
// The TbV variants of a frame: the true map and the six synthetic changes, with the class
// indices of the reference's dataset loader (docs/method.md §8.2).
#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

// The change types, one row each: everything that differs between types is a column here, and
// the enum, the names, the class-indexed arrays, the perturber's dispatch and the ego-view gate
// are all expanded from these rows (docs/architecture.md, "Adding a change type"). Row order is
// class-index order, which is also the order perturb_frame draws the changes in.
//
// Columns: enumerator, class index, name (the reference's folder name), the function that
// applies it (Perturbation f(const LocalMap&, const PerturbOptions&, PerturbRng&), declared in
// perturb/perturbations.h from this list), the geometry the ego-view gate tests
// (ChangedGeometry, perturb/perturbations.h), the perturb.* keys it reads besides
// perturb.fringe_m (space-separated; configs/default.yaml documents them). The last three are
// expanded only in perturb/ and above: map/ does not link perturb/.
//
// no_change (class 0, the true map) is no row: it is drawn by no function.
#define TBV_SYNTHETIC_CHANGES(ROW)                                                                          \
  ROW(DeleteCrosswalk, 1, "delete_crosswalk", delete_crosswalk, DeletedCrosswalks, "")                      \
  ROW(InsertCrosswalk, 2, "insert_crosswalk", insert_crosswalk, InsertedCrosswalks,                         \
      "perturb.max_attempts perturb.crosswalk_intersection_weight perturb.crosswalk_other_weight "          \
      "perturb.crosswalk_centerline_points perturb.crosswalk_width_mean_m "                                 \
      "perturb.crosswalk_width_sigma_m perturb.crosswalk_width_min_m perturb.crosswalk_width_max_m "        \
      "perturb.crosswalk_max_iou")                                                                          \
  ROW(ChangeLaneMarkingColor, 3, "change_lane_marking_color", change_lane_marking_color, EditedSides,       \
      "perturb.walk_length perturb.structure_change_allows_implicit")                                       \
  ROW(DeleteLaneMarking, 4, "delete_lane_marking", delete_lane_marking, EditedSides, "perturb.walk_length") \
  ROW(AddBikeLane, 5, "add_bike_lane", add_bike_lane, BikeLanes,                                            \
      "perturb.max_attempts perturb.bike_lane_walk_length perturb.bike_lane_style")                         \
  ROW(ChangeLaneBoundaryDashSolid, 6, "change_lane_boundary_dash_solid", change_lane_boundary_dash_solid,   \
      EditedSides, "perturb.walk_length perturb.structure_change_allows_implicit")

namespace tbv {

enum class ChangeType : int {
  NoChange = 0,
#define TBV_CHANGE_ENUMERATOR(type, index, ...) type = index,
  TBV_SYNTHETIC_CHANGES(TBV_CHANGE_ENUMERATOR)
#undef TBV_CHANGE_ENUMERATOR
};

struct ChangeTypeInfo {
  ChangeType type;
  int class_index;
  std::string_view name;
};

/// Every variant in class-index order: no_change, then the rows of TBV_SYNTHETIC_CHANGES.
inline constexpr std::array kChangeTypes = {
    ChangeTypeInfo{ChangeType::NoChange, 0, "no_change"},  // the true map
#define TBV_CHANGE_INFO(type, index, name, ...) ChangeTypeInfo{ChangeType::type, index, name},
    TBV_SYNTHETIC_CHANGES(TBV_CHANGE_INFO)
#undef TBV_CHANGE_INFO
};

/// The number of variants (= of class indices), no_change included.
inline constexpr std::size_t kChangeTypeCount = kChangeTypes.size();
/// The number of synthetic changes (every variant but no_change).
inline constexpr std::size_t kSyntheticChangeCount = kChangeTypeCount - 1;

// Class indices are the positions in kChangeTypes, so class_index() and the class-indexed arrays
// need no lookup.
static_assert(
    [] {
      for (std::size_t i = 0; i < kChangeTypeCount; ++i) {
        if (kChangeTypes[i].class_index != static_cast<int>(i) ||
            static_cast<int>(kChangeTypes[i].type) != kChangeTypes[i].class_index) {
          return false;
        }
      }
      return true;
    }(),
    "TBV_SYNTHETIC_CHANGES: class indices must be 1, 2, ... in row order");

inline constexpr std::array<ChangeType, kChangeTypeCount> kAllVariants = [] {
  std::array<ChangeType, kChangeTypeCount> out{};
  for (std::size_t i = 0; i < kChangeTypeCount; ++i) out[i] = kChangeTypes[i].type;
  return out;
}();

/// "no_change", "delete_crosswalk", ... (the reference's folder names).
std::string_view to_string(ChangeType type);
std::optional<ChangeType> parse_change_type(std::string_view text);
inline int class_index(ChangeType type) {
  return static_cast<int>(type);
}

}  // namespace tbv
