#pragma once
// Two spinning 32-beam LiDARs (up_lidar, down_lidar) merged into one sweep in the ego frame.
// Every ray is cast from the pose at the sweep timestamp, so the points are motion-compensated
// to the sweep time exactly (TbV sweeps carry no per-point offsets). Returns within max range
// on the ground and on the boxes; intensity from the surface brightness (paint is bright).
#include <cstdint>
#include <vector>

#include "geometry/se3.h"
#include "sim/sim_scene.h"
#include "sim/sim_types.h"
#include "sim/world_texture.h"

namespace tbv::sim {

struct LidarOptions {
  double azimuth_step_deg = 0.8;
  double max_range_m = 200.0;
  double min_range_m = 1.0;
};

struct LidarPoint {
  float x = 0, y = 0, z = 0;  // ego frame, metres (written as float16)
  std::uint8_t intensity = 0;
  std::uint8_t laser_number = 0;
};

/// Evenly spaced elevations of a 32-beam unit, -25 .. +15 degrees.
std::vector<double> default_beam_elevations_deg();

std::vector<LidarPoint> simulate_sweep(const SimScene& scene, const WorldTexture& texture,
                                       const SensorRig& rig, const SE3& city_SE3_ego,
                                       const LidarOptions& options, std::uint64_t noise_seed);

}  // namespace tbv::sim
