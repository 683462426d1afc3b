#pragma once
// The 15 AV2 lane-mark types, parsed from and printed to their JSON strings. An unknown string
// is an input error (the loader reports it with the lane id), never silently mapped.
#include <array>
#include <cstdint>
#include <optional>
#include <string_view>

namespace tbv {

enum class LaneMarkType : std::uint8_t {
  DashSolidYellow,
  DashSolidWhite,
  DashedWhite,
  DashedYellow,
  DoubleSolidYellow,
  DoubleSolidWhite,
  DoubleDashYellow,
  DoubleDashWhite,
  SolidYellow,
  SolidWhite,
  SolidDashWhite,
  SolidDashYellow,
  SolidBlue,
  None,
  Unknown
};

inline constexpr std::array<LaneMarkType, 15> kAllLaneMarkTypes = {LaneMarkType::DashSolidYellow,
                                                                   LaneMarkType::DashSolidWhite,
                                                                   LaneMarkType::DashedWhite,
                                                                   LaneMarkType::DashedYellow,
                                                                   LaneMarkType::DoubleSolidYellow,
                                                                   LaneMarkType::DoubleSolidWhite,
                                                                   LaneMarkType::DoubleDashYellow,
                                                                   LaneMarkType::DoubleDashWhite,
                                                                   LaneMarkType::SolidYellow,
                                                                   LaneMarkType::SolidWhite,
                                                                   LaneMarkType::SolidDashWhite,
                                                                   LaneMarkType::SolidDashYellow,
                                                                   LaneMarkType::SolidBlue,
                                                                   LaneMarkType::None,
                                                                   LaneMarkType::Unknown};

/// "DASHED_WHITE" etc.
std::string_view to_string(LaneMarkType type);
std::optional<LaneMarkType> parse_lane_mark_type(std::string_view text);

enum class MarkColor : std::uint8_t { White, Yellow, Blue, Implicit };
/// The pattern of one painted line of a mark.
enum class StrokePattern : std::uint8_t { Solid, Dashed };

MarkColor mark_color(LaneMarkType type);  // NONE/UNKNOWN -> Implicit
bool is_painted(LaneMarkType type);       // everything except NONE (and UNKNOWN)
bool is_double(LaneMarkType type);        // DOUBLE_*, SOLID_DASH_*, DASH_SOLID_*

enum class LaneType : std::uint8_t { Vehicle, Bike, Bus };
std::string_view to_string(LaneType type);
std::optional<LaneType> parse_lane_type(std::string_view text);

}  // namespace tbv
