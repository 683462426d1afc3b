#pragma once
// Renders one camera image by ray casting the true world: a ray through every pixel centre,
// K coordinates (u, v) with the calibrated principal point (the project's convention,
// geometry/pinhole_camera.h: pixel (u, v) is centred at K coordinate (u, v)), nearest hit in the Embree
// scene, colour from the world texture (ground) or the box colour, a sky gradient where nothing is hit, then
// the ego-vehicle body polygon (TbV mask polygons) painted over, per-camera gain / white balance and seeded
// sensor noise. The ground colour comes either from the analytic texture or from a TextureCache
// (pre-filtered, mip-mapped; see texture_cache.h). Packets of 16 pixels of one row (rtcIntersect16, coherent)
// in 16x16 tiles, TBB over tiles; each packet is aimed, lit, hazed, noised and quantised in
// structure-of-arrays passes over its 16 lanes (SSE2 where libm would block vectorisation). The result does
// not depend on the thread count.
#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "geometry/se3.h"
#include "sim/sim_scene.h"
#include "sim/sim_types.h"
#include "sim/texture_cache.h"
#include "sim/world_texture.h"

namespace tbv::sim {

struct CameraRenderOptions {
  Rgb sky_horizon{206, 213, 224};
  Rgb sky_zenith{104, 146, 206};
  Rgb body_color{36, 37, 40};
  Eigen::Vector3d sun_direction{0.35, 0.25, 0.90};  // city frame, towards the sun
  double haze_distance_m = 900.0;                   // exp(-d / this) blend towards the horizon colour
  double max_range_m = 1000.0;
  double gain_jitter = 0.04;  // per-camera, per-channel gain in [1 - j, 1 + j] (seeded)
  double noise_sigma = 1.5;   // grey levels, per pixel and channel (seeded)
  bool draw_body = true;
};

/// The TbV ego-body polygon for `camera` scaled to its image size (empty for the 4 cameras
/// that do not see the body). Vertices (u, v) in pixels.
std::vector<cv::Point> ego_body_polygon(const SimCamera& camera);

/// Renders an 8-bit RGB image with the ground colour evaluated analytically per pixel
/// (texture.color_at with the pixel's ground footprint; exact but ~145 ns per pixel).
/// `noise_seed` drives gain and noise (derive it from the log id, camera and timestamp).
cv::Mat render_camera(const SimScene& scene, const WorldTexture& texture, const SimCamera& camera,
                      const SE3& city_SE3_ego, const CameraRenderOptions& options, std::uint64_t noise_seed);
/// Same image with the ground colour sampled bilinearly from the nearest level of the
/// pre-filtered texture cache (what tbv-simulate uses; share one cache across all images of a log).
cv::Mat render_camera(const SimScene& scene, const TextureCache& cache, const SimCamera& camera,
                      const SE3& city_SE3_ego, const CameraRenderOptions& options, std::uint64_t noise_seed);

}  // namespace tbv::sim
