#include "core/viewpoint.h"

#include "core/error.h"

namespace tbv {

Viewpoint viewpoint_of(const Config& config) {
  const std::string value = config.option<std::string>("viewpoint");
  if (value == "bev") return Viewpoint::Bev;
  if (value == "egoview") return Viewpoint::EgoView;
  if (value == "both") return Viewpoint::Both;
  fail(config.origin(), "viewpoint must be bev, egoview or both, got '{}'", value);
}

std::string_view to_string(Viewpoint viewpoint) {
  switch (viewpoint) {
    case Viewpoint::Bev: return "bev";
    case Viewpoint::EgoView: return "egoview";
    case Viewpoint::Both: return "both";
  }
  return "both";
}

}  // namespace tbv
