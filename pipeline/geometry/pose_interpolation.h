#pragma once
// A time series of poses (city_SE3_egovehicle) with exact lookup by int64 timestamp, as the
// AV2 API does, and an optional interpolated lookup (slerp for rotation, linear for
// translation) between the two neighbouring poses when they are at most `max_gap_ns` apart.
// Timestamps are int64 nanoseconds and are only ever compared and subtracted as integers.
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "geometry/se3.h"

namespace tbv {

/// Pose at fraction f in [0, 1] from a (f = 0) to b (f = 1): slerp on the shortest arc for the
/// rotation, linear for the translation.
SE3 interpolate_pose(const SE3& a, const SE3& b, double fraction);

/// One row of a pose table in the file's column layout (scalar-first quaternion, metres).
struct PoseRow {
  std::int64_t timestamp_ns = 0;
  double qw = 1.0, qx = 0.0, qy = 0.0, qz = 0.0;
  double tx = 0.0, ty = 0.0, tz = 0.0;
};

class PoseTable {
 public:
  struct Lookup {
    SE3 pose;
    bool interpolated = false;  // false: an exact timestamp match
    std::int64_t gap_ns = 0;    // interpolated: distance between the two bracketing poses
  };

  PoseTable() = default;
  /// Validates untrusted rows: every quaternion finite with a norm > 1e-6 (normalised here),
  /// every translation finite, timestamps strictly increasing. Errors are
  /// tbv::Error(source, "row <i>: ...") with the 0-based row index.
  static PoseTable from_rows(std::span<const PoseRow> rows, const std::string& source);
  /// Already validated poses; timestamps must be strictly increasing (checked).
  PoseTable(std::vector<std::int64_t> timestamps, std::vector<SE3> poses, std::string source);

  std::size_t size() const { return timestamps_.size(); }
  bool empty() const { return timestamps_.empty(); }
  const std::vector<std::int64_t>& timestamps() const { return timestamps_; }
  const std::vector<SE3>& poses() const { return poses_; }
  const std::string& source() const { return source_; }

  /// The pose whose timestamp equals `t` exactly, else nullopt.
  std::optional<SE3> exact(std::int64_t t) const;
  /// Exact match if there is one; otherwise interpolated between the last pose before and the
  /// first pose after `t` when their timestamps differ by at most max_gap_ns. nullopt outside
  /// the table or across a larger gap (never extrapolates).
  std::optional<Lookup> lookup(std::int64_t t, std::int64_t max_gap_ns) const;
  /// lookup() or tbv::Error(source, "no pose at <t> (...)").
  Lookup at(std::int64_t t, std::int64_t max_gap_ns) const;

 private:
  std::vector<std::int64_t> timestamps_;
  std::vector<SE3> poses_;
  std::string source_;
};

}  // namespace tbv
