#include "sim/camera_simulator.h"

#include <opencv2/imgproc.hpp>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace tbv::sim {

std::vector<cv::Point> ego_body_polygon(const SimCamera& cam) {
  // TbV mask polygons (docs/method.md §4.4): front centre at 1550x2048, the rear two drawn at
  // full resolution 2048x1550 (TbV scales them by 0.5 for its 1024x775 images).
  std::vector<cv::Point2d> pts;
  double ref_w = 2048, ref_h = 1550;
  if (cam.name == "ring_front_center") {
    pts = {{0, 2048},   {0, 1887},    {303, 1804},  {602, 1765},
           {951, 1780}, {1256, 1800}, {1544, 1880}, {1549, 2048}};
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

constexpr int kTile = 16;  // pixels per side of a TBB work item
// One Embree packet is 16 consecutive pixels of one image row: lane i = pixel (px + i, py). On
// the ground a row of pixels spreads much less than a column does (a row step moves the hit
// along the line of sight, by d^2 / (h f) at distance d from a camera h above the ground), so a
// row packet touches fewer BVH leaves than a 4 x 4 one and is more often all sky (the measured
// difference is in docs/stages/simulate.md, Performance).
constexpr int kLanes = 16;

/// Square roots of 16 non-negative floats. std::sqrt keeps errno semantics, which stops the
/// compiler from vectorising it; the SSE instruction is the same correctly rounded operation.
void sqrt16(float* x) {
#if defined(__SSE2__)
  for (int i = 0; i < kLanes; i += 4) _mm_store_ps(x + i, _mm_sqrt_ps(_mm_load_ps(x + i)));
#else
  for (int i = 0; i < kLanes; ++i) x[i] = std::sqrt(x[i]);
#endif
}

/// round(clamp(rgb * gain + sigma * noise, 0, 255)) of 16 lanes (half up), as integers.
void quantise16(const float* rgb, float gain, float sigma, const float* noise, std::int32_t* out) {
#if defined(__SSE2__)
  const __m128 g = _mm_set1_ps(gain), s = _mm_set1_ps(sigma), lo = _mm_setzero_ps(), hi = _mm_set1_ps(255.0f);
  const __m128 half = _mm_set1_ps(0.5f);
  for (int i = 0; i < kLanes; i += 4) {
    const __m128 noisy =
        _mm_add_ps(_mm_mul_ps(_mm_load_ps(rgb + i), g), _mm_mul_ps(s, _mm_load_ps(noise + i)));
    const __m128 clamped = _mm_min_ps(_mm_max_ps(noisy, lo), hi);
    _mm_store_si128(reinterpret_cast<__m128i*>(out + i), _mm_cvttps_epi32(_mm_add_ps(clamped, half)));
  }
#else
  for (int i = 0; i < kLanes; ++i) {
    const float noisy = rgb[i] * gain + sigma * noise[i];
    out[i] = static_cast<std::int32_t>(std::clamp(noisy, 0.0f, 255.0f) + 0.5f);
  }
#endif
}

/// Unit-variance sensor noise shared by every image: kNoiseEntries pixels x 3 channels, each
/// value the sum of three hashed 7-bit uniforms at their bin centres, rescaled (approximately
/// standard normal), stored exactly as (2 s - 381) / 128 in int16. An image reads it from a
/// seeded offset (pixel p uses entry (offset + p) mod kNoiseEntries): the noise differs between
/// images and timestamps, never repeats within an image (4 Mi entries, more than the largest
/// image's pixels), costs one load per pixel and channel, and does not depend on the thread count.
constexpr std::size_t kNoiseEntries = std::size_t{1} << 22;

struct NoiseTable {
  std::vector<std::int16_t> channel[3];
  NoiseTable() {
    constexpr std::uint64_t kFields = 0x7Full | (0x7Full << 21) | (0x7Full << 42);
    for (auto& c : channel) c.resize(kNoiseEntries);
    for (std::size_t k = 0; k < kNoiseEntries; ++k) {
      // One 64-bit hash holds 3 channels x 3 seven-bit uniforms (channel c in bits 21c ..
      // 21c + 20); the three fields of all channels are summed at once, each sum (< 512) in its slot.
      const std::uint64_t h = mix64(0x5E4501A7E5u ^ k);
      const std::uint64_t sums = (h & kFields) + ((h >> 7) & kFields) + ((h >> 14) & kFields);
      for (int ch = 0; ch < 3; ++ch)
        channel[ch][k] = static_cast<std::int16_t>(2 * static_cast<int>((sums >> (21 * ch)) & 511) - 381);
    }
  }
};

const NoiseTable& noise_table() {
  static const NoiseTable table;
  return table;
}

/// Haze weight 1 - exp(-t / haze_distance) tabulated over [0, max_range] (nearest entry: the
/// weight changes by < 3e-4 between entries, a hundredth of a grey level).
constexpr int kHazeSteps = 4096;

/// What every packet of one image shares.
struct Frame {
  int width = 0, height = 0;
  Eigen::Vector3d origin;                 // camera centre, city frame
  float r0[3], r1[3], r2[3];              // camera x, y, z axes in the city frame
  std::vector<float> a_col, b_row;        // camera-frame ray (a_u, b_v, 1) per column / row
  cv::Mat body;                           // 255 on the ego body; empty when the camera sees none
  const std::uint8_t* body_px = nullptr;  // body.data (nullptr: no body), read per ray
  float sun[3];
  float gain[3];
  float noise_sigma = 0, inv_fx = 0, max_range = 0;
  std::vector<float> haze;     // kHazeSteps + 1 weights, entry k at t = k * max_range / kHazeSteps
  float haze_index_scale = 0;  // t -> entry
  const NoiseTable* noise = nullptr;
  std::size_t noise_offset = 0;  // seeded start of this image in the noise table
};

/// One packet in structure-of-arrays form.
struct Packet {
  alignas(64) float dx[kLanes], dy[kLanes], dz[kLanes];  // unit ray directions, city frame
  alignas(64) float lit[kLanes];                         // sun lighting of the hit surface
  alignas(64) float rgb[3][kLanes];                      // colour before gain and noise
  bool valid[kLanes];                                    // cast: inside the image, off the body
  SimScene::Hits16 hits;
};

Frame make_frame(const SimCamera& cam, const SE3& city_SE3_ego, const CameraRenderOptions& o,
                 std::uint64_t seed) {
  Frame f;
  f.width = cam.width;
  f.height = cam.height;
  const auto polygon = ego_body_polygon(cam);
  if (o.draw_body && !polygon.empty()) {
    f.body = cv::Mat::zeros(cam.height, cam.width, CV_8U);
    std::vector<std::vector<cv::Point>> polys{polygon};
    cv::fillPoly(f.body, polys, cv::Scalar(255), cv::LINE_8);
    cv::polylines(f.body, polys, true, cv::Scalar(255), 1, cv::LINE_8);  // outline included, like PIL
    f.body_px = f.body.data;
  }
  const SE3 city_SE3_cam = city_SE3_ego * cam.ego_SE3_cam;
  const Eigen::Matrix3d R = city_SE3_cam.rotation();
  f.origin = city_SE3_cam.translation();
  const Eigen::Vector3d sun = o.sun_direction.normalized();
  for (int k = 0; k < 3; ++k) {
    f.r0[k] = static_cast<float>(R(k, 0));
    f.r1[k] = static_cast<float>(R(k, 1));
    f.r2[k] = static_cast<float>(R(k, 2));
    f.sun[k] = static_cast<float>(sun[k]);
    f.gain[k] = static_cast<float>(
        1.0 + o.gain_jitter * (static_cast<double>(mix64(seed + 17 + k) % 20001) / 10000.0 - 1.0));
  }
  f.a_col.resize(static_cast<std::size_t>(cam.width));
  f.b_row.resize(static_cast<std::size_t>(cam.height));
  for (int u = 0; u < cam.width; ++u)
    f.a_col[static_cast<std::size_t>(u)] = static_cast<float>((u - cam.cx) / cam.fx);
  for (int v = 0; v < cam.height; ++v)
    f.b_row[static_cast<std::size_t>(v)] = static_cast<float>((v - cam.cy) / cam.fy);
  f.noise_sigma = static_cast<float>(o.noise_sigma);
  f.inv_fx = static_cast<float>(1.0 / cam.fx);
  f.max_range = static_cast<float>(o.max_range_m);
  f.haze.resize(kHazeSteps + 1);
  for (int k = 0; k <= kHazeSteps; ++k)
    f.haze[static_cast<std::size_t>(k)] =
        static_cast<float>(-std::expm1(-o.max_range_m * k / kHazeSteps / o.haze_distance_m));
  f.haze_index_scale = static_cast<float>(kHazeSteps / o.max_range_m);
  f.noise = &noise_table();
  f.noise_offset = static_cast<std::size_t>(mix64(seed));
  return f;
}

/// Unit city-frame directions of the packet's rays and which of them are cast. Pixels past the
/// right image edge reuse the edge pixel's ray and are not cast.
void aim_rays(const Frame& f, int px, int py, Packet& p) {
  alignas(64) float a[kLanes], len[kLanes];
  const float b = f.b_row[static_cast<std::size_t>(py)];
  const std::uint8_t* body =
      f.body_px ? f.body_px + static_cast<std::size_t>(py) * static_cast<std::size_t>(f.width) : nullptr;
  for (int i = 0; i < kLanes; ++i) {
    const auto u = static_cast<std::size_t>(std::min(px + i, f.width - 1));
    a[i] = f.a_col[u];
    p.valid[i] = px + i < f.width && (!body || body[u] == 0);
  }
  // R is a rotation, so |a r0 + b r1 + r2| = sqrt(a^2 + b^2 + 1).
  for (int i = 0; i < kLanes; ++i) len[i] = a[i] * a[i] + b * b + 1.0f;
  sqrt16(len);
  // Local copies: the compiler cannot prove the packet's stores leave the frame alone.
  const float r0x = f.r0[0], r0y = f.r0[1], r0z = f.r0[2], r1x = f.r1[0], r1y = f.r1[1], r1z = f.r1[2];
  const float r2x = f.r2[0], r2y = f.r2[1], r2z = f.r2[2];
  for (int i = 0; i < kLanes; ++i) {
    const float s = 1.0f / len[i];
    p.dx[i] = (a[i] * r0x + b * r1x + r2x) * s;
    p.dy[i] = (a[i] * r0y + b * r1y + r2y) * s;
    p.dz[i] = (a[i] * r0z + b * r1z + r2z) * s;
  }
}

/// Sun lighting of each hit and the sky blend weight of each ray (vectorisable passes).
void light_and_sky(const Frame& f, Packet& p, float* sky_w) {
  const SimScene::Hits16& h = p.hits;
  const float sx = f.sun[0], sy = f.sun[1], sz = f.sun[2];
  for (int i = 0; i < kLanes; ++i) {
    const float lit = h.nx[i] * sx + h.ny[i] * sy + h.nz[i] * sz;
    p.lit[i] = lit > 0.0f ? lit : 0.0f;
    const float z = p.dz[i] * (1.0f / 0.45f);
    sky_w[i] = z < 0.0f ? 0.0f : (z > 1.0f ? 1.0f : z);
  }
  sqrt16(sky_w);
}

/// Colour of every lane before haze, gain and noise: body, sky, box or ground.
template <class Ground>
void shade(const Frame& f, const SimScene& scene, const CameraRenderOptions& o, int py, const float* sky_w,
           Ground& ground, Packet& p) {
  const SimScene::Hits16& h = p.hits;
  for (int i = 0; i < kLanes; ++i) {
    Rgb c;
    if (!p.valid[i]) {
      c = o.body_color * static_cast<float>(1.0 - 0.15 * (py - f.height * 0.8) / (f.height * 0.2));
    } else if (!h.hit[i]) {
      c = o.sky_horizon + (o.sky_zenith - o.sky_horizon) * sky_w[i];
    } else if (h.box[i] >= 0) {
      c = scene.boxes()[static_cast<std::size_t>(h.box[i])].color * (0.55f + 0.45f * p.lit[i]);
    } else {
      const float cos_inc =
          std::max(std::abs(h.nx[i] * p.dx[i] + h.ny[i] * p.dy[i] + h.nz[i] * p.dz[i]), 0.1f);
      const double x = f.origin.x() + static_cast<double>(p.dx[i]) * h.t[i];
      const double y = f.origin.y() + static_cast<double>(p.dy[i]) * h.t[i];
      c = ground(x, y, h.t[i] * f.inv_fx / cos_inc) * (0.78f + 0.22f * p.lit[i]);
    }
    for (int ch = 0; ch < 3; ++ch) p.rgb[ch][i] = c[ch];
  }
}

/// Blends hit surfaces towards the horizon colour with distance.
void apply_haze(const Frame& f, const CameraRenderOptions& o, Packet& p) {
  alignas(64) float w[kLanes];
  const float scale = f.haze_index_scale, max_range = f.max_range;
  const float* haze = f.haze.data();
  for (int i = 0; i < kLanes; ++i) {
    const int k = static_cast<int>(std::min(p.hits.t[i], max_range) * scale + 0.5f);  // t >= 0
    const float weight = haze[k];
    w[i] = p.hits.hit[i] ? weight : 0.0f;
  }
  for (int ch = 0; ch < 3; ++ch) {
    const float horizon = o.sky_horizon[ch];
    for (int i = 0; i < kLanes; ++i) p.rgb[ch][i] += (horizon - p.rgb[ch][i]) * w[i];
  }
}

/// Sensor noise of the packet's lanes in grey levels per unit sigma, channel by channel.
void pixel_noise(const Frame& f, int px, int py, float (&noise)[3][kLanes]) {
  const std::size_t row = f.noise_offset + static_cast<std::size_t>(py) * static_cast<std::size_t>(f.width);
  for (int ch = 0; ch < 3; ++ch) {
    const std::int16_t* table = f.noise->channel[ch].data();
    for (int i = 0; i < kLanes; ++i) {
      const auto u = static_cast<std::size_t>(std::min(px + i, f.width - 1));
      noise[ch][i] = static_cast<float>(table[(row + u) & (kNoiseEntries - 1)]) * (1.0f / 128.0f);
    }
  }
}

/// Gain, seeded sensor noise and quantisation; writes the packet's pixels inside the image.
void write_pixels(const Frame& f, int px, int py, const Packet& p, cv::Mat& image) {
  alignas(64) float value[3][kLanes];
  pixel_noise(f, px, py, value);
  alignas(64) std::int32_t level[3][kLanes];
  for (int ch = 0; ch < 3; ++ch) quantise16(p.rgb[ch], f.gain[ch], f.noise_sigma, value[ch], level[ch]);
  auto* out = image.ptr<std::uint8_t>(py) + 3 * px;
  const int lanes = std::min(kLanes, f.width - px);
  for (int i = 0; i < lanes; ++i, out += 3)
    for (int ch = 0; ch < 3; ++ch) out[ch] = static_cast<std::uint8_t>(level[ch][i]);
}

/// The renderer proper. `make_ground()` is called once per TBB task and returns a callable
/// (x, y, footprint) -> ground colour, so a task can keep private lookup state (a cache cursor).
template <class MakeGround>
cv::Mat render_with(const SimScene& scene, const SimCamera& cam, const SE3& city_SE3_ego,
                    const CameraRenderOptions& o, std::uint64_t noise_seed, const MakeGround& make_ground) {
  const Frame f = make_frame(cam, city_SE3_ego, o, noise_seed);
  cv::Mat image(f.height, f.width, CV_8UC3);
  const int tiles_x = (f.width + kTile - 1) / kTile, tiles_y = (f.height + kTile - 1) / kTile;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_x * tiles_y), [&](const tbb::blocked_range<int>& range) {
    auto ground = make_ground();
    Packet p;
    alignas(64) float sky_w[kLanes];
    for (int tile = range.begin(); tile != range.end(); ++tile) {
      const int tx = (tile % tiles_x) * kTile, ty = (tile / tiles_x) * kTile;
      for (int py = ty; py < std::min(ty + kTile, f.height); ++py)
        for (int px = tx; px < tx + kTile; px += kLanes) {
          aim_rays(f, px, py, p);
          scene.cast16(f.origin, p.dx, p.dy, p.dz, p.valid, f.max_range, p.hits);
          light_and_sky(f, p, sky_w);
          shade(f, scene, o, py, sky_w, ground, p);
          apply_haze(f, o, p);
          write_pixels(f, px, py, p, image);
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
  Rgb operator()(double x, double y, double footprint) {
    return cache.sample_nearest_level(x, y, footprint, cursor);
  }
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
