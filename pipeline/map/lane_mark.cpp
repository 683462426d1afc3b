#include "map/lane_mark.h"

#include <utility>

namespace tbv {

namespace {

// The JSON spelling of each LaneMarkType, in enum order.
constexpr std::array<std::pair<LaneMarkType, std::string_view>, 15> kMarkNames = {{
    {LaneMarkType::DashSolidYellow, "DASH_SOLID_YELLOW"},
    {LaneMarkType::DashSolidWhite, "DASH_SOLID_WHITE"},
    {LaneMarkType::DashedWhite, "DASHED_WHITE"},
    {LaneMarkType::DashedYellow, "DASHED_YELLOW"},
    {LaneMarkType::DoubleSolidYellow, "DOUBLE_SOLID_YELLOW"},
    {LaneMarkType::DoubleSolidWhite, "DOUBLE_SOLID_WHITE"},
    {LaneMarkType::DoubleDashYellow, "DOUBLE_DASH_YELLOW"},
    {LaneMarkType::DoubleDashWhite, "DOUBLE_DASH_WHITE"},
    {LaneMarkType::SolidYellow, "SOLID_YELLOW"},
    {LaneMarkType::SolidWhite, "SOLID_WHITE"},
    {LaneMarkType::SolidDashWhite, "SOLID_DASH_WHITE"},
    {LaneMarkType::SolidDashYellow, "SOLID_DASH_YELLOW"},
    {LaneMarkType::SolidBlue, "SOLID_BLUE"},
    {LaneMarkType::None, "NONE"},
    {LaneMarkType::Unknown, "UNKNOWN"},
}};

constexpr std::array<std::pair<LaneType, std::string_view>, 3> kLaneTypeNames = {{
    {LaneType::Vehicle, "VEHICLE"},
    {LaneType::Bike, "BIKE"},
    {LaneType::Bus, "BUS"},
}};

}  // namespace

std::string_view to_string(LaneMarkType type) {
  for (const auto& [value, name] : kMarkNames)
    if (value == type) return name;
  return "INVALID";
}

std::optional<LaneMarkType> parse_lane_mark_type(std::string_view text) {
  for (const auto& [value, name] : kMarkNames)
    if (name == text) return value;
  return std::nullopt;
}

MarkColor mark_color(LaneMarkType type) {
  switch (type) {
    case LaneMarkType::DashSolidWhite:
    case LaneMarkType::DashedWhite:
    case LaneMarkType::DoubleSolidWhite:
    case LaneMarkType::DoubleDashWhite:
    case LaneMarkType::SolidWhite:
    case LaneMarkType::SolidDashWhite: return MarkColor::White;
    case LaneMarkType::DashSolidYellow:
    case LaneMarkType::DashedYellow:
    case LaneMarkType::DoubleSolidYellow:
    case LaneMarkType::DoubleDashYellow:
    case LaneMarkType::SolidYellow:
    case LaneMarkType::SolidDashYellow: return MarkColor::Yellow;
    case LaneMarkType::SolidBlue: return MarkColor::Blue;
    case LaneMarkType::None:
    case LaneMarkType::Unknown: return MarkColor::Implicit;
  }
  return MarkColor::Implicit;
}

bool is_painted(LaneMarkType type) {
  return type != LaneMarkType::None && type != LaneMarkType::Unknown;
}

bool is_double(LaneMarkType type) {
  switch (type) {
    case LaneMarkType::DoubleSolidYellow:
    case LaneMarkType::DoubleSolidWhite:
    case LaneMarkType::DoubleDashYellow:
    case LaneMarkType::DoubleDashWhite:
    case LaneMarkType::SolidDashWhite:
    case LaneMarkType::SolidDashYellow:
    case LaneMarkType::DashSolidYellow:
    case LaneMarkType::DashSolidWhite: return true;
    default: return false;
  }
}

std::string_view to_string(LaneType type) {
  for (const auto& [value, name] : kLaneTypeNames)
    if (value == type) return name;
  return "INVALID";
}

std::optional<LaneType> parse_lane_type(std::string_view text) {
  for (const auto& [value, name] : kLaneTypeNames)
    if (name == text) return value;
  return std::nullopt;
}

}  // namespace tbv
