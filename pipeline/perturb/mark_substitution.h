#pragma once
// The lane-mark substitution tables of the colour and the dash/solid changes (tbv-method.md
// §7.5), plus the painted substitutes for implicit (NONE) boundaries in the structure change,
// which the paper allows and the reference does not (docs/stages/perturb.md).
#include <span>

#include "map/lane_mark.h"

namespace tbv {

/// New types a colour change may draw for `current` (uniformly); empty = no entry.
std::span<const LaneMarkType> colour_substitutes(LaneMarkType current);
/// New types a dash/solid change may draw; NONE has entries only when `allow_implicit`.
std::span<const LaneMarkType> structure_substitutes(LaneMarkType current, bool allow_implicit);

}  // namespace tbv
