#pragma once
// Small value types shared by the simulator parts: colours, obstacles, the sensor rig.
#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/se3.h"

namespace tbv::sim {

/// splitmix64 finaliser: the simulator's per-pixel / per-ray hash (fixed forever).
inline std::uint64_t mix64(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Linear 0..255 RGB, kept in float until the image is quantised.
using Rgb = Eigen::Vector3f;

/// An axis-aligned box obstacle (a parked car) in the city frame.
struct SimBox {
  Eigen::Vector3d min_corner;
  Eigen::Vector3d max_corner;
  Rgb color{40.0f, 40.0f, 45.0f};
  std::string label = "parked_car";
};

/// A pinhole camera of the rig (ideal, undistorted, as the released TbV images are).
/// Kept private to the simulator: geometry/pinhole_camera.h was not available when this was
/// written, and the simulator must not share code paths with the pipeline's camera anyway.
struct SimCamera {
  std::string name;
  int width = 0;
  int height = 0;
  double fx = 0, fy = 0, cx = 0, cy = 0;
  double k1 = 0, k2 = 0, k3 = 0;  // written to intrinsics.feather as information only
  SE3 ego_SE3_cam;
  int phase_offset_ns = 0;  // exposure phase within the 50 ms camera period

  /// Projects an ego-frame point; false when behind the camera (z <= 0).
  bool project_ego(const Eigen::Vector3d& p_ego, double& u, double& v) const {
    const Eigen::Vector3d p = ego_SE3_cam.inverse() * p_ego;
    if (p.z() <= 0) return false;
    u = fx * p.x() / p.z() + cx;
    v = fy * p.y() / p.z() + cy;
    return true;
  }
};

/// One spinning LiDAR unit: beam elevations in its own frame, mounted by ego_SE3_lidar.
struct SimLidar {
  std::string name;
  SE3 ego_SE3_lidar;
  std::vector<double> elevations_deg;
  int first_laser_number = 0;
};

struct SensorRig {
  std::vector<SimCamera> cameras;  // calibration row order (ring_front_center first)
  std::vector<SimLidar> lidars;    // up_lidar, down_lidar
  const SimCamera* find_camera(const std::string& name) const {
    for (const auto& c : cameras)
      if (c.name == name) return &c;
    return nullptr;
  }
};

}  // namespace tbv::sim
