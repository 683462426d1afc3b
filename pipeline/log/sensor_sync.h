#pragma once
// Sensor synchronisation as av2 `SynchronizationDB` does it: for a LiDAR sweep at time L the
// image of a camera is the one with the smallest |t - L| (ties go to the earlier image), and it
// is accepted only when |t - L| <= tolerance (inclusive: exactly 25 ms is accepted).
#include <cstdint>
#include <optional>
#include <span>

namespace tbv {

struct ImageMatch {
  std::size_t index = 0;          // into the camera's sorted timestamp list
  std::int64_t timestamp_ns = 0;  // the image's timestamp
  std::int64_t dt_ns = 0;         // timestamp_ns - lidar_ns (negative: the image is earlier)
};

/// Nearest timestamp in `sorted_timestamps` (strictly increasing) to `lidar_ns`, or nullopt when
/// the list is empty or the nearest one is more than tolerance_ns away.
std::optional<ImageMatch> nearest_image(std::span<const std::int64_t> sorted_timestamps,
                                        std::int64_t lidar_ns, std::int64_t tolerance_ns);

/// Milliseconds from config to integer nanoseconds (rounded to the nearest ns).
std::int64_t milliseconds_to_ns(double ms);

}  // namespace tbv
