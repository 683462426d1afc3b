#include "map/change_type.h"

namespace tbv {

std::string_view to_string(ChangeType type) {
  const int index = class_index(type);
  if (index < 0 || index >= static_cast<int>(kChangeTypeCount)) return "unknown";
  return kChangeTypes[static_cast<std::size_t>(index)].name;
}

std::optional<ChangeType> parse_change_type(std::string_view text) {
  for (const ChangeTypeInfo& info : kChangeTypes)
    if (info.name == text) return info.type;
  return std::nullopt;
}

}  // namespace tbv
