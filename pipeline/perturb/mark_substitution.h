#pragma once
// The lane-mark substitution tables of the colour and the dash/solid changes (docs/method.md
// §7.5), plus the painted substitutes for implicit (NONE) boundaries in the structure change,
// which the paper allows and the reference does not (docs/stages/perturb.md).
#include <optional>
#include <span>

#include "map/change_type.h"
#include "map/lane_mark.h"

namespace tbv {

/// New types a colour change may draw for `current` (uniformly); empty = no entry.
/// `structure_allows_implicit` is perturb.structure_change_allows_implicit: when the dash/solid
/// change may paint an implicit boundary (NONE -> SOLID_WHITE, NONE -> DASHED_WHITE), those two
/// edits belong to it alone and leave NONE's colour entry, so every edit has one class.
std::span<const LaneMarkType> colour_substitutes(LaneMarkType current, bool structure_allows_implicit);
/// New types a dash/solid change may draw; NONE has entries only when `allow_implicit`.
std::span<const LaneMarkType> structure_substitutes(LaneMarkType current, bool allow_implicit);

/// The class of the edit `from` -> `to` of one marking: ChangeLaneMarkingColor or
/// ChangeLaneBoundaryDashSolid, nullopt when neither table holds it. Never both (the tables
/// above are disjoint by construction; tests assert it).
std::optional<ChangeType> mark_edit_class(LaneMarkType from, LaneMarkType to, bool structure_allows_implicit);

}  // namespace tbv
