#pragma once
// Ego trajectories. Procedural: drive the centreline of a lane route (approach, one
// intersection lane, exit) at a cruise speed, slowing smoothly for turns and braking to a stop
// at the end of the route; ego z = ground + 0.33 m, roll and pitch from the ground normal.
// Real-log: the real poses, interpolated (slerp + linear) at the simulated timestamps.
#include <cstdint>
#include <vector>

#include "geometry/polyline.h"
#include "geometry/se3.h"
#include "map/vector_map.h"
#include "sim/ground_surface.h"
#include "sim/procedural_town.h"

namespace tbv::sim {

struct DriveOptions {
  double cruise_speed_mps = 10.0;
  double turn_speed_mps = 7.0;
  double brake_mps2 = 2.0;
  double ego_height_m = 0.33;      // rear-axle origin above the ground
  double turn_at_fraction = 0.45;  // the intersection entry is reached at this fraction of the drive
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  /// city_SE3_egovehicle at a log timestamp.
  virtual SE3 pose_at(std::int64_t timestamp_ns) const = 0;
};

class RouteDrive : public Trajectory {
 public:
  RouteDrive(const VectorMap& map, const TownRoute& route, const AnalyticGround& ground,
             const DriveOptions& options, std::int64_t start_ns, double duration_s);
  SE3 pose_at(std::int64_t timestamp_ns) const override;
  const Polyline2& path() const { return path_; }
  /// Arc length along path() driven at time t (seconds after the start).
  double arc_length_at(double t) const;

 private:
  Eigen::Vector2d point(double s) const;
  const AnalyticGround& ground_;
  DriveOptions o_;
  std::int64_t start_ns_;
  Polyline2 path_;
  std::vector<double> cum_;
  std::vector<double> s_of_ms_;  // arc length every millisecond
};

class LoggedPoses : public Trajectory {
 public:
  /// Reads <log>/city_SE3_egovehicle.feather.
  explicit LoggedPoses(const std::filesystem::path& pose_file);
  SE3 pose_at(std::int64_t timestamp_ns) const override;
  std::int64_t first() const { return ts_.front(); }
  std::int64_t last() const { return ts_.back(); }

 private:
  std::vector<std::int64_t> ts_;
  std::vector<SE3> poses_;
};

}  // namespace tbv::sim
