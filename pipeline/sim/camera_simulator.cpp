#include "sim/camera_simulator.h"

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "core/hash.h"

namespace tbv::sim {

namespace {

constexpr int kTile = 16;

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

/// Approximately standard-normal value from a hash (sum of three uniforms, rescaled).
float hashed_gaussian(std::uint64_t h) {
  const float a = static_cast<float>(h & 0xFFFFF) / 1048576.0f;
  const float b = static_cast<float>((h >> 20) & 0xFFFFF) / 1048576.0f;
  const float c = static_cast<float>((h >> 40) & 0xFFFFF) / 1048576.0f;
  return (a + b + c - 1.5f) * 2.0f;
}

Rgb sky_color(const Eigen::Vector3d& dir_city, const CameraRenderOptions& o) {
  const double t = std::clamp(dir_city.z() / 0.45, 0.0, 1.0);
  return o.sky_horizon + (o.sky_zenith - o.sky_horizon) * static_cast<float>(std::sqrt(t));
}

}  // namespace

std::vector<cv::Point> ego_body_polygon(const SimCamera& cam) {
  // TbV mask polygons (tbv-method.md §4.4): front centre at 1550x2048, the rear two drawn at
  // full resolution 2048x1550 (TbV scales them by 0.5 for its 1024x775 images).
  std::vector<cv::Point2d> pts;
  double ref_w = 2048, ref_h = 1550;
  if (cam.name == "ring_front_center") {
    pts = {{0, 2048}, {0, 1887}, {303, 1804}, {602, 1765}, {951, 1780}, {1256, 1800}, {1544, 1880}, {1549, 2048}};
    ref_w = 1550;
    ref_h = 2048;
  } else if (cam.name == "ring_rear_right") {
    pts = {{511, 1549}, {511, 1540}, {985, 1376}, {1203, 1334}, {1405, 1305}, {2046, 1318}, {2047, 1549}};
  } else if (cam.name == "ring_rear_left") {
    pts = {{0, 1359},    {12, 1359},   {335, 1330},  {620, 1322},  {708, 1355}, {889, 1364},
           {1036, 1376}, {1161, 1397}, {1539, 1540}, {1539, 1549}, {0, 1549}};
  }
  std::vector<cv::Point> out;
  for (const auto& p : pts)
    out.emplace_back(static_cast<int>(std::lround(p.x * cam.width / ref_w)),
                     static_cast<int>(std::lround(p.y * cam.height / ref_h)));
  return out;
}

namespace {

/// The renderer proper. `make_ground()` is called once per TBB task and returns a callable
/// (x, y, footprint) -> ground colour, so a task can keep private lookup state (a cache cursor).
template <class MakeGround>
cv::Mat render_with(const SimScene& scene, const SimCamera& cam, const SE3& city_SE3_ego, const CameraRenderOptions& o,
                    std::uint64_t noise_seed, const MakeGround& make_ground) {
  const int W = cam.width, H = cam.height;
  cv::Mat image(H, W, CV_8UC3);
  cv::Mat body = cv::Mat::zeros(H, W, CV_8U);
  const auto polygon = ego_body_polygon(cam);
  if (o.draw_body && !polygon.empty()) {
    std::vector<std::vector<cv::Point>> polys{polygon};
    cv::fillPoly(body, polys, cv::Scalar(255), cv::LINE_8);
    cv::polylines(body, polys, true, cv::Scalar(255), 1, cv::LINE_8);  // outline included, like PIL
  }
  const SE3 city_SE3_cam = city_SE3_ego * cam.ego_SE3_cam;
  const Eigen::Matrix3d R = city_SE3_cam.rotation();
  const Eigen::Vector3d origin = city_SE3_cam.translation();
  const Eigen::Vector3d sun = o.sun_direction.normalized();
  Rgb gain;
  for (int c = 0; c < 3; ++c)
    gain[c] = static_cast<float>(1.0 + o.gain_jitter * (static_cast<double>(mix(noise_seed + 17 + c) % 20001) / 10000.0 - 1.0));

  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y), [&](const tbb::blocked_range<int>& range) {
    auto ground = make_ground();
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
      for (int py = ty; py < ty + kTile; py += 4)
        for (int px = tx; px < tx + kTile; px += 4) {
          Eigen::Vector3d dirs[16];
          bool valid[16];
          RayHit hits[16];
          for (int i = 0; i < 16; ++i) {
            const int u = px + i % 4, v = py + i / 4;
            valid[i] = u < W && v < H && body.at<std::uint8_t>(std::min(v, H - 1), std::min(u, W - 1)) == 0;
            const Eigen::Vector3d d_cam((u + 0.5 - cam.cx) / cam.fx, (v + 0.5 - cam.cy) / cam.fy, 1.0);
            dirs[i] = (R * d_cam).normalized();
          }
          scene.cast16(origin, dirs, valid, o.max_range_m, hits);
          for (int i = 0; i < 16; ++i) {
            const int u = px + i % 4, v = py + i / 4;
            if (u >= W || v >= H) continue;
            Rgb c;
            if (!valid[i]) {
              c = o.body_color * static_cast<float>(1.0 - 0.15 * (v - H * 0.8) / (H * 0.2));
            } else if (!hits[i].hit) {
              c = sky_color(dirs[i], o);
            } else {
              const RayHit& h = hits[i];
              const double shade = 0.78 + 0.22 * std::max(0.0, h.normal.dot(sun));
              if (h.box >= 0) {
                c = scene.boxes()[static_cast<std::size_t>(h.box)].color * static_cast<float>(0.55 + 0.45 * std::max(0.0, h.normal.dot(sun)));
              } else {
                const double cos_inc = std::max(std::abs(h.normal.dot(dirs[i])), 0.1);
                const double footprint = h.t / cam.fx / cos_inc;
                c = ground(h.point.x(), h.point.y(), footprint) * static_cast<float>(shade);
              }
              const float haze = static_cast<float>(1.0 - std::exp(-h.t / o.haze_distance_m));
              c = c + (o.sky_horizon - c) * haze;
            }
            const std::uint64_t ph = mix(noise_seed ^ (static_cast<std::uint64_t>(v) * static_cast<std::uint64_t>(W) + static_cast<std::uint64_t>(u)));
            auto* out = image.ptr<std::uint8_t>(v) + 3 * u;
            for (int ch = 0; ch < 3; ++ch) {
              const float noisy = c[ch] * gain[ch] + static_cast<float>(o.noise_sigma) * hashed_gaussian(mix(ph + ch));
              out[ch] = static_cast<std::uint8_t>(std::clamp(std::lround(noisy), 0L, 255L));
            }
          }
        }
    }
  });
  return image;
}


/// Ground colours from the cache; owns the task's cursor.
struct CachedGround {
  const TextureCache& cache;
  TextureCache::Cursor cursor;
  Rgb operator()(double x, double y, double footprint) { return cache.sample(x, y, footprint, cursor); }
};

}  // namespace

cv::Mat render_camera(const SimScene& scene, const WorldTexture& texture, const SimCamera& cam,
                      const SE3& city_SE3_ego, const CameraRenderOptions& o, std::uint64_t noise_seed) {
  return render_with(scene, cam, city_SE3_ego, o, noise_seed, [&texture] {
    return [&texture](double x, double y, double footprint) { return texture.color_at(x, y, footprint); };
  });
}

cv::Mat render_camera(const SimScene& scene, const TextureCache& cache, const SimCamera& cam,
                      const SE3& city_SE3_ego, const CameraRenderOptions& o, std::uint64_t noise_seed) {
  return render_with(scene, cam, city_SE3_ego, o, noise_seed, [&cache] { return CachedGround{cache}; });
}

}  // namespace tbv::sim
