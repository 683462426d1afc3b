#include "log/sensor_sync.h"

#include <algorithm>
#include <cmath>

namespace tbv {

std::optional<ImageMatch> nearest_image(std::span<const std::int64_t> ts, std::int64_t lidar_ns,
                                        std::int64_t tolerance_ns) {
  if (ts.empty()) return std::nullopt;
  const auto after = static_cast<std::size_t>(std::lower_bound(ts.begin(), ts.end(), lidar_ns) - ts.begin());
  std::size_t best = after;
  if (after == ts.size()) {
    best = after - 1;
  } else if (after > 0) {
    // Both neighbours exist; the earlier one wins a tie, as numpy's argmin over |dt| does.
    const std::int64_t d_before = lidar_ns - ts[after - 1];
    const std::int64_t d_after = ts[after] - lidar_ns;
    best = d_before <= d_after ? after - 1 : after;
  }
  const std::int64_t dt = ts[best] - lidar_ns;
  if ((dt < 0 ? -dt : dt) > tolerance_ns) return std::nullopt;
  return ImageMatch{best, ts[best], dt};
}

std::int64_t milliseconds_to_ns(double ms) {
  return std::llround(ms * 1e6);
}

}  // namespace tbv
