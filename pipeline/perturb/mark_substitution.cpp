#include "perturb/mark_substitution.h"

#include <algorithm>
#include <array>

namespace tbv {
namespace {

using M = LaneMarkType;

constexpr std::array kSolidWhiteColour{M::SolidYellow, M::None};
constexpr std::array kDashedWhiteColour{M::DashedYellow, M::None};
constexpr std::array kDoubleSolidWhiteColour{M::DoubleSolidYellow};
constexpr std::array kDoubleDashWhiteColour{M::DoubleDashYellow};
constexpr std::array kDoubleDashYellowColour{M::DoubleDashWhite};
constexpr std::array kDashedYellowColour{M::DashedWhite, M::None};
constexpr std::array kDoubleSolidYellowColour{M::DoubleSolidWhite};
constexpr std::array kSolidYellowColour{M::SolidWhite, M::None};
// The reference's placeholder choice for the mixed yellow marks.
constexpr std::array kMixedYellowColour{M::DoubleDashWhite};
constexpr std::array kNoneColour{
    M::SolidWhite,      M::SolidDashYellow, M::DoubleSolidWhite, M::DoubleDashYellow,  M::SolidYellow,
    M::DoubleDashWhite, M::DashedYellow,    M::DashSolidYellow,  M::DoubleSolidYellow, M::DashedWhite};
// The same without the two edits the dash/solid change owns when it may paint implicit
// boundaries (kNoneStructure below), in the same order.
constexpr std::array kNoneColourWithoutStructure{M::SolidDashYellow, M::DoubleSolidWhite, M::DoubleDashYellow,
                                                 M::SolidYellow,     M::DoubleDashWhite,  M::DashedYellow,
                                                 M::DashSolidYellow, M::DoubleSolidYellow};

constexpr std::array kSolidWhiteStructure{M::DashedWhite, M::DoubleSolidWhite, M::DoubleDashWhite};
constexpr std::array kDashedWhiteStructure{M::SolidWhite};
constexpr std::array kDoubleSolidWhiteStructure{M::DashedWhite};
constexpr std::array kDoubleDashWhiteStructure{M::SolidWhite, M::DashedWhite};
constexpr std::array kSolidYellowStructure{M::DashedYellow, M::DoubleDashYellow, M::DoubleSolidYellow};
constexpr std::array kDashedYellowStructure{M::SolidYellow, M::DoubleSolidYellow};
constexpr std::array kDoubleSolidYellowStructure{M::DashedYellow, M::SolidYellow};
constexpr std::array kDoubleDashYellowStructure{M::SolidYellow, M::DoubleSolidYellow};
constexpr std::array kSolidDashYellowStructure{M::SolidYellow, M::DoubleDashYellow, M::DoubleSolidYellow};
constexpr std::array kDashSolidYellowStructure{M::SolidYellow, M::DoubleSolidYellow};
// An implicit boundary painted: the two single white patterns, the commonest painted lane
// dividers (our choice; the paper names no table for it).
constexpr std::array kNoneStructure{M::SolidWhite, M::DashedWhite};

}  // namespace

std::span<const LaneMarkType> colour_substitutes(LaneMarkType current, bool structure_allows_implicit) {
  switch (current) {
    case M::SolidWhite: return kSolidWhiteColour;
    case M::DashedWhite: return kDashedWhiteColour;
    case M::DoubleSolidWhite: return kDoubleSolidWhiteColour;
    case M::DoubleDashWhite: return kDoubleDashWhiteColour;
    case M::DoubleDashYellow: return kDoubleDashYellowColour;
    case M::DashedYellow: return kDashedYellowColour;
    case M::DoubleSolidYellow: return kDoubleSolidYellowColour;
    case M::SolidYellow: return kSolidYellowColour;
    case M::SolidDashYellow:
    case M::DashSolidYellow: return kMixedYellowColour;
    case M::None:
      return structure_allows_implicit ? std::span<const LaneMarkType>(kNoneColourWithoutStructure)
                                       : std::span<const LaneMarkType>(kNoneColour);
    default: return {};
  }
}

std::span<const LaneMarkType> structure_substitutes(LaneMarkType current, bool allow_implicit) {
  switch (current) {
    case M::SolidWhite: return kSolidWhiteStructure;
    case M::DashedWhite: return kDashedWhiteStructure;
    case M::DoubleSolidWhite: return kDoubleSolidWhiteStructure;
    case M::DoubleDashWhite: return kDoubleDashWhiteStructure;
    case M::SolidYellow: return kSolidYellowStructure;
    case M::DashedYellow: return kDashedYellowStructure;
    case M::DoubleSolidYellow: return kDoubleSolidYellowStructure;
    case M::DoubleDashYellow: return kDoubleDashYellowStructure;
    case M::SolidDashYellow: return kSolidDashYellowStructure;
    case M::DashSolidYellow: return kDashSolidYellowStructure;
    case M::None:
      return allow_implicit ? std::span<const LaneMarkType>(kNoneStructure) : std::span<const LaneMarkType>();
    default: return {};
  }
}

std::optional<ChangeType> mark_edit_class(LaneMarkType from, LaneMarkType to,
                                          bool structure_allows_implicit) {
  const auto holds = [to](std::span<const LaneMarkType> list) {
    return std::find(list.begin(), list.end(), to) != list.end();
  };
  if (holds(colour_substitutes(from, structure_allows_implicit))) return ChangeType::ChangeLaneMarkingColor;
  if (holds(structure_substitutes(from, structure_allows_implicit)))
    return ChangeType::ChangeLaneBoundaryDashSolid;
  return std::nullopt;
}

}  // namespace tbv
