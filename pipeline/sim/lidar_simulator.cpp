#include "sim/lidar_simulator.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace tbv::sim {

std::vector<double> default_beam_elevations_deg() {
  std::vector<double> e;
  for (int i = 0; i < 32; ++i) e.push_back(-25.0 + 40.0 * i / 31.0);
  return e;
}

std::vector<LidarPoint> simulate_sweep(const SimScene& scene, const WorldTexture& texture,
                                       const SensorRig& rig, const SE3& city_SE3_ego, const LidarOptions& o,
                                       std::uint64_t noise_seed) {
  const int steps = std::max(1, static_cast<int>(std::lround(360.0 / o.azimuth_step_deg)));
  const SE3 ego_SE3_city = city_SE3_ego.inverse();
  std::vector<LidarPoint> points;
  for (const SimLidar& unit : rig.lidars) {
    const int beams = static_cast<int>(unit.elevations_deg.size());
    const SE3 city_SE3_lidar = city_SE3_ego * unit.ego_SE3_lidar;
    std::vector<LidarPoint> slots(static_cast<std::size_t>(steps) * beams);
    std::vector<std::uint8_t> ok(slots.size(), 0);
    tbb::parallel_for(0, steps, [&](int a) {
      const double az = a * 2.0 * M_PI / steps;
      for (int b = 0; b < beams; ++b) {
        const double el = unit.elevations_deg[static_cast<std::size_t>(b)] * M_PI / 180.0;
        const Eigen::Vector3d d_l(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
        const Eigen::Vector3d dir = city_SE3_lidar.rotate(d_l);
        const RayHit h = scene.cast(city_SE3_lidar.translation(), dir, o.max_range_m, o.min_range_m);
        if (!h.hit) continue;
        double brightness;
        if (h.box >= 0)
          brightness = 50.0;
        else
          brightness = texture.color_at(h.point.x(), h.point.y(), 0.05).mean();
        const std::uint64_t hh =
            mix64(noise_seed ^ (static_cast<std::uint64_t>(a) << 8 | static_cast<std::uint64_t>(b)));
        const double jitter = static_cast<double>(hh % 7) - 3.0;
        const double intensity =
            std::clamp(3.0 + 0.55 * std::max(0.0, brightness - 60.0) + jitter, 0.0, 255.0);
        const Eigen::Vector3d p = ego_SE3_city * h.point;
        const std::size_t slot = static_cast<std::size_t>(a) * beams + b;
        slots[slot] = {static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z()),
                       static_cast<std::uint8_t>(std::lround(intensity)),
                       static_cast<std::uint8_t>(unit.first_laser_number + b)};
        ok[slot] = 1;
      }
    });
    for (std::size_t i = 0; i < slots.size(); ++i)
      if (ok[i]) points.push_back(slots[i]);
  }
  return points;
}

}  // namespace tbv::sim
