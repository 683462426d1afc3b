#pragma once
// How a lane-boundary mark is drawn in the BEV map raster: its colour and its strokes (one
// line on the boundary, or two lines offset to either side, each solid or dashed).
//
// The side rule for the mixed types (docs/method.md §5.5, AV2 convention: a double mark is named
// from the lane's inside outward): the FIRST-named pattern lies on the lane side. The lane side
// of a right boundary is to the left of its direction of travel, that of a left boundary to the
// right. DASH_SOLID_WHITE, which the reference rejects, is drawn as the mirror image of
// SOLID_DASH_WHITE by the same rule (a documented deviation).
#include <cstdint>
#include <vector>

#include "map/lane_mark.h"
#include "map/local_map.h"  // BoundarySide

namespace tbv {

/// An 8-bit RGB colour (the order in which rasters are stored).
struct Rgb {
  std::uint8_t r = 0;
  std::uint8_t g = 0;
  std::uint8_t b = 0;
  bool operator==(const Rgb&) const = default;
};

/// The BEV palette (docs/method.md §5.4).
namespace bev_colour {
inline constexpr Rgb kBackground{0, 0, 0};
inline constexpr Rgb kDrivableArea{100, 100, 100};
inline constexpr Rgb kLanePolygon{169, 169, 169};
inline constexpr Rgb kWhite{255, 255, 255};
inline constexpr Rgb kYellow{250, 210, 1};
/// Implicit boundaries (NONE), UNKNOWN and, as in the reference BEV, SOLID_BLUE.
inline constexpr Rgb kRed{255, 0, 0};
inline constexpr Rgb kStopLine{255, 255, 255};
inline constexpr Rgb kCrosswalkGray{169, 169, 169};
inline constexpr Rgb kCrosswalkWhite{255, 255, 255};
}  // namespace bev_colour

/// White for *_WHITE, yellow for *_YELLOW, red for everything else (NONE, UNKNOWN, SOLID_BLUE).
Rgb bev_mark_colour(LaneMarkType type);

/// One painted line of a mark. `offset_side` is 0 for a line on the boundary, +1 for the copy
/// offset to the LEFT of the boundary's direction, -1 for the copy to the right.
struct MarkStroke {
  StrokePattern pattern = StrokePattern::Solid;
  int offset_side = 0;
  bool operator==(const MarkStroke&) const = default;
};

/// The strokes of a mark on the given side: one stroke (offset 0) for single marks (SOLID_*,
/// DASHED_*, NONE, UNKNOWN), two (left copy first, then right) for DOUBLE_*, SOLID_DASH_* and
/// DASH_SOLID_*. Defined for all 15 types; never throws.
std::vector<MarkStroke> mark_strokes(LaneMarkType type, BoundarySide side);

}  // namespace tbv
