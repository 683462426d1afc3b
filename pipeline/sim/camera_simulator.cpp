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

/// Approximately standard-normal value from the low 21 bits of a hash (sum of three 7-bit
/// uniforms at their bin centres, rescaled to unit variance).
float hashed_gaussian21(std::uint64_t h) {
  const auto sum = static_cast<float>((h & 127) + ((h >> 7) & 127) + ((h >> 14) & 127));
  return ((sum + 1.5f) / 128.0f - 1.5f) * 2.0f;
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
  const Eigen::Vector3f sun = o.sun_direction.normalized().cast<float>();
  Rgb gain;
  for (int c = 0; c < 3; ++c)
    gain[c] = static_cast<float>(1.0 + o.gain_jitter * (static_cast<double>(mix(noise_seed + 17 + c) % 20001) / 10000.0 - 1.0));

  // Camera-frame ray direction (a_u, b_v, 1) per column and row; the city direction is
  // a_u R.col(0) + b_v R.col(1) + R.col(2), of length sqrt(a_u^2 + b_v^2 + 1) (R is a rotation).
  std::vector<double> a_col(static_cast<std::size_t>(W)), b_row(static_cast<std::size_t>(H));
  for (int u = 0; u < W; ++u) a_col[static_cast<std::size_t>(u)] = (u + 0.5 - cam.cx) / cam.fx;
  for (int v = 0; v < H; ++v) b_row[static_cast<std::size_t>(v)] = (v + 0.5 - cam.cy) / cam.fy;
  const Eigen::Vector3d r0 = R.col(0), r1 = R.col(1), r2 = R.col(2);
  const auto noise_sigma = static_cast<float>(o.noise_sigma);
  const double inv_fx = 1.0 / cam.fx;
  const float inv_haze = static_cast<float>(1.0 / o.haze_distance_m);

  const int tiles_x = (W + kTile - 1) / kTile, tiles_y = (H + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y), [&](const tbb::blocked_range<int>& range) {
    auto ground = make_ground();
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
      for (int py = ty; py < ty + kTile; py += 4)
        for (int px = tx; px < tx + kTile; px += 4) {
          alignas(64) float dx[16], dy[16], dz[16];
          bool valid[16];
          SimScene::Hits16 hits;
          for (int i = 0; i < 16; ++i) {
            const int u = std::min(px + i % 4, W - 1), v = std::min(py + i / 4, H - 1);
            valid[i] = px + i % 4 < W && py + i / 4 < H && body.at<std::uint8_t>(v, u) == 0;
            const double a = a_col[static_cast<std::size_t>(u)], b = b_row[static_cast<std::size_t>(v)];
            const Eigen::Vector3d d = (a * r0 + b * r1 + r2) * (1.0 / std::sqrt(a * a + b * b + 1.0));
            dx[i] = static_cast<float>(d.x());
            dy[i] = static_cast<float>(d.y());
            dz[i] = static_cast<float>(d.z());
          }
          scene.cast16(origin, dx, dy, dz, valid, static_cast<float>(o.max_range_m), hits);
          for (int i = 0; i < 16; ++i) {
            const int u = px + i % 4, v = py + i / 4;
            if (u >= W || v >= H) continue;
            Rgb c;
            if (!valid[i]) {
              c = o.body_color * static_cast<float>(1.0 - 0.15 * (v - H * 0.8) / (H * 0.2));
            } else if (!hits.hit[i]) {
              c = sky_color(Eigen::Vector3d(dx[i], dy[i], dz[i]), o);
            } else {
              const float lit = std::max(0.0f, hits.nx[i] * sun.x() + hits.ny[i] * sun.y() + hits.nz[i] * sun.z());
              const float t = hits.t[i];
              if (hits.box[i] >= 0) {
                c = scene.boxes()[static_cast<std::size_t>(hits.box[i])].color * (0.55f + 0.45f * lit);
              } else {
                const float cos_inc =
                    std::max(std::abs(hits.nx[i] * dx[i] + hits.ny[i] * dy[i] + hits.nz[i] * dz[i]), 0.1f);
                const double x = origin.x() + static_cast<double>(dx[i]) * t;
                const double y = origin.y() + static_cast<double>(dy[i]) * t;
                c = ground(x, y, t * inv_fx / cos_inc) * (0.78f + 0.22f * lit);
              }
              const float haze = 1.0f - std::exp(-t * inv_haze);
              c = c + (o.sky_horizon - c) * haze;
            }
            // One 64-bit hash per pixel: 3 channels x 3 seven-bit uniforms.
            const std::uint64_t ph = mix(noise_seed ^ (static_cast<std::uint64_t>(v) * static_cast<std::uint64_t>(W) + static_cast<std::uint64_t>(u)));
            auto* out = image.ptr<std::uint8_t>(v) + 3 * u;
            for (int ch = 0; ch < 3; ++ch) {
              const float noisy = c[ch] * gain[ch] + noise_sigma * hashed_gaussian21(ph >> (21 * ch));
              // Round half up after clamping (non-negative, so no libm call is needed).
              out[ch] = static_cast<std::uint8_t>(std::clamp(noisy, 0.0f, 255.0f) + 0.5f);
            }
          }
        }
    }
  });
  return image;
}


/// Ground colours from the cache; owns the task's cursor.
struct CachedGround {
  explicit CachedGround(const TextureCache& c) : cache(c) {}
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
  return render_with(scene, cam, city_SE3_ego, o, noise_seed, [&cache] { return CachedGround(cache); });
}

}  // namespace tbv::sim
