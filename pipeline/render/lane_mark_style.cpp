#include "render/lane_mark_style.h"

#include <optional>

namespace tbv {
namespace {

// The two patterns of a double mark in name order (inside first).
struct NamedPair {
  StrokePattern first;
  StrokePattern second;
};

std::optional<NamedPair> double_patterns(LaneMarkType type) {
  using T = LaneMarkType;
  constexpr auto kSolid = StrokePattern::Solid;
  constexpr auto kDashed = StrokePattern::Dashed;
  switch (type) {
    case T::DoubleSolidWhite:
    case T::DoubleSolidYellow: return NamedPair{kSolid, kSolid};
    case T::DoubleDashWhite:
    case T::DoubleDashYellow: return NamedPair{kDashed, kDashed};
    case T::SolidDashWhite:
    case T::SolidDashYellow: return NamedPair{kSolid, kDashed};
    case T::DashSolidWhite:
    case T::DashSolidYellow: return NamedPair{kDashed, kSolid};
    default: return std::nullopt;
  }
}

}  // namespace

Rgb bev_mark_colour(LaneMarkType type) {
  switch (mark_color(type)) {
    case MarkColor::White: return bev_colour::kWhite;
    case MarkColor::Yellow: return bev_colour::kYellow;
    case MarkColor::Blue:  // the reference BEV has no blue: it falls through to red
    case MarkColor::Implicit: break;
  }
  return bev_colour::kRed;
}

std::vector<MarkStroke> mark_strokes(LaneMarkType type, BoundarySide side) {
  if (const auto pair = double_patterns(type)) {
    // The lane interior is left of a right boundary and right of a left boundary.
    const int lane_side = side == BoundarySide::Right ? +1 : -1;
    const StrokePattern left = lane_side > 0 ? pair->first : pair->second;
    const StrokePattern right = lane_side > 0 ? pair->second : pair->first;
    return {MarkStroke{left, +1}, MarkStroke{right, -1}};
  }
  const bool dashed = type == LaneMarkType::DashedWhite || type == LaneMarkType::DashedYellow;
  return {MarkStroke{dashed ? StrokePattern::Dashed : StrokePattern::Solid, 0}};
}

}  // namespace tbv
