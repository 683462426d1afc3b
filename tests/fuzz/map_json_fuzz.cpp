// Fuzzes the vector-map parser: any input must parse or throw tbv::Error (nlohmann exceptions are
// converted inside parse), never crash. A parsed map must round-trip through to_json_text and
// its derived geometry must be computable.
#include <cstdint>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "map/local_map.h"
#include "map/vector_map.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const tbv::VectorMap map = tbv::VectorMap::parse(text, "fuzz.json");
    const tbv::VectorMap back = tbv::VectorMap::parse(map.to_json_text(), "round-trip.json");
    if (!(back == map)) std::abort();
    for (const auto& lane : map.lane_segments) {
      if (lane.polygon().size() != lane.left_boundary.size() + lane.right_boundary.size() + 1) std::abort();
      if (lane.centerline(10).size() != 10) std::abort();
    }
    if (!map.lane_segments.empty()) {
      const auto& p = map.lane_segments.front().right_boundary.front();
      const tbv::MapIndex index(map);
      const tbv::LocalMap local = tbv::LocalMap::build(map, {p.x(), p.y()}, {}, &index);
      if (!local.contains_lane(map.lane_segments.front().id)) std::abort();  // its own vertex is within range
    }
  } catch (const tbv::Error&) {
    // Rejected input.
  }
  return 0;
}
