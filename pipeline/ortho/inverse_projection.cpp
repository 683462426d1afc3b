#include "ortho/inverse_projection.h"

#include <embree3/rtcore.h>
#include <oneapi/tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "core/error.h"
#include "ortho/hole_fill.h"

namespace tbv {
namespace {

constexpr int kTile = 64;  // culling tile, BEV pixels per side

/// Per-image constants of the projection.
struct View {
  const CameraImage* image = nullptr;
  Eigen::Matrix3d cam_R_city;
  Eigen::Vector3d centre;        // camera centre, city
  Eigen::Vector3f centre_local;  // in the Embree scene's frame
  double fx = 1, fy = 1, cx = 0, cy = 0, focal = 1;
  int width = 0, height = 0;
};

View make_view(const CameraImage& image, const EmbreeScene& scene) {
  View v;
  v.image = &image;
  const SE3 city_SE3_cam = image.city_SE3_camera();
  v.cam_R_city = city_SE3_cam.rotation().transpose();
  v.centre = city_SE3_cam.translation();
  v.centre_local = scene.to_local(v.centre);
  v.fx = image.camera.fx();
  v.fy = image.camera.fy();
  v.cx = image.camera.cx();
  v.cy = image.camera.cy();
  v.focal = std::sqrt(v.fx * v.fy);
  v.width = image.camera.width();
  v.height = image.camera.height();
  TBV_CHECK(image.rgb.type() == CV_8UC3 && image.rgb.cols == v.width && image.rgb.rows == v.height,
            image.camera.name(), "image size does not match the camera");
  return v;
}

struct TileBox {
  int c0 = 0, c1 = 0, r0 = 0, r1 = 0;  // pixel ranges [c0, c1) x [r0, r1)
  Eigen::Vector3d lo, hi;              // city box of the tile's ground points
};

/// True when no pixel of the tile can be seen by the view (conservative).
bool culled(const TileBox& box, const View& v, const OrthoOptions& o) {
  const Eigen::Vector3d nearest = v.centre.cwiseMax(box.lo).cwiseMin(box.hi);
  if ((nearest - v.centre).norm() > o.max_range_m) return true;
  int behind = 0, left = 0, right = 0, above = 0, below = 0;
  for (int k = 0; k < 8; ++k) {
    const Eigen::Vector3d corner((k & 1) ? box.hi.x() : box.lo.x(), (k & 2) ? box.hi.y() : box.lo.y(),
                                 (k & 4) ? box.hi.z() : box.lo.z());
    const Eigen::Vector3d p = v.cam_R_city * (corner - v.centre);
    if (p.z() <= o.min_range_m) {
      ++behind;
      continue;
    }
    const double u = v.fx * p.x() / p.z() + v.cx, w = v.fy * p.y() / p.z() + v.cy;
    left += u < 0 ? 1 : 0;
    right += u > v.width - 1 ? 1 : 0;
    above += w < 0 ? 1 : 0;
    below += w > v.height - 1 ? 1 : 0;
  }
  if (behind == 8) return true;
  if (behind > 0) return false;  // the box straddles the image plane: keep it
  return left == 8 || right == 8 || above == 8 || below == 8;
}

bool masked_around(const cv::Mat& mask, int u0, int v0, int u1, int v1) {
  if (mask.empty()) return false;
  return mask.at<std::uint8_t>(v0, u0) != 0 || mask.at<std::uint8_t>(v0, u1) != 0 ||
         mask.at<std::uint8_t>(v1, u0) != 0 || mask.at<std::uint8_t>(v1, u1) != 0;
}

cv::Vec3b bilinear(const cv::Mat& rgb, double u, double v) {
  const int u0 = static_cast<int>(std::floor(u)), v0 = static_cast<int>(std::floor(v));
  const int u1 = std::min(u0 + 1, rgb.cols - 1), v1 = std::min(v0 + 1, rgb.rows - 1);
  const double fu = u - u0, fv = v - v0;
  const cv::Vec3b& a = rgb.at<cv::Vec3b>(v0, u0);
  const cv::Vec3b& b = rgb.at<cv::Vec3b>(v0, u1);
  const cv::Vec3b& c = rgb.at<cv::Vec3b>(v1, u0);
  const cv::Vec3b& d = rgb.at<cv::Vec3b>(v1, u1);
  cv::Vec3b out;
  for (int k = 0; k < 3; ++k) {
    const double top = a[k] + fu * (b[k] - a[k]);
    const double bottom = c[k] + fu * (d[k] - c[k]);
    out[k] = static_cast<std::uint8_t>(std::clamp(std::lround(top + fv * (bottom - top)), 0L, 255L));
  }
  return out;
}

/// A pixel that beats its current best in one view and needs the occlusion test.
struct Candidate {
  int index = 0;  // within the tile
  Eigen::Vector3f dir;
  float distance = 0;
  double u = 0, v = 0;
  ObservationKey key = kNoObservation;
};

/// Runs the occlusion rays of `candidates` in 16-ray packets; clears `visible[i]` when blocked.
void test_visibility(const EmbreeScene& scene, const View& view, const OrthoOptions& o,
                     const std::vector<Candidate>& candidates, std::vector<char>& visible) {
  visible.assign(candidates.size(), 1);
  for (std::size_t base = 0; base < candidates.size(); base += 16) {
    alignas(64) int valid[16];
    alignas(64) RTCRay16 ray;
    for (int k = 0; k < 16; ++k) {
      const std::size_t i = base + static_cast<std::size_t>(k);
      valid[k] = 0;
      ray.org_x[k] = view.centre_local.x();
      ray.org_y[k] = view.centre_local.y();
      ray.org_z[k] = view.centre_local.z();
      ray.dir_x[k] = ray.dir_y[k] = 0.0f;
      ray.dir_z[k] = 1.0f;
      ray.tnear[k] = 0.0f;
      ray.tfar[k] = 0.0f;
      ray.mask[k] = 0xFFFFFFFFu;
      ray.flags[k] = 0;
      ray.time[k] = 0.0f;
      ray.id[k] = 0;
      if (i >= candidates.size()) continue;
      const float tfar = candidates[i].distance - static_cast<float>(o.occlusion_epsilon_m);
      const auto tnear = static_cast<float>(o.min_range_m);
      if (tfar <= tnear) continue;  // nothing can lie between: visible
      valid[k] = -1;
      ray.dir_x[k] = candidates[i].dir.x();
      ray.dir_y[k] = candidates[i].dir.y();
      ray.dir_z[k] = candidates[i].dir.z();
      ray.tnear[k] = tnear;
      ray.tfar[k] = tfar;
    }
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcOccluded16(valid, scene.handle(), &context, &ray);
    for (int k = 0; k < 16; ++k)
      if (valid[k] != 0 && ray.tfar[k] == -std::numeric_limits<float>::infinity())
        visible[base + static_cast<std::size_t>(k)] = 0;
  }
}

}  // namespace

InverseProjector::InverseProjector(const TriangleMesh& city_mesh, const EmbreeScene& scene,
                                   const OrthoOptions& options, const GroundRaster* raster)
    : mesh_(city_mesh), scene_(scene), options_(options), raster_(raster) {}

HeightTable InverseProjector::height_table(const BevCanvas& canvas) const {
  const int n = canvas.size_px();
  HeightTable table;
  table.z = cv::Mat(n, n, CV_32F, cv::Scalar(std::numeric_limits<float>::quiet_NaN()));
  table.tri = cv::Mat(n, n, CV_32S, cv::Scalar(-1));
  // Pixel-space triangles, bucketed by 64-row band in mesh order (first triangle wins on edges).
  struct PixelTriangle {
    std::uint32_t index;
    std::array<Eigen::Vector2d, 3> p;
    std::array<double, 3> z;
    int c0, c1, r0, r1;  // inclusive pixel-centre ranges
  };
  const int bands = (n + kTile - 1) / kTile;
  std::vector<std::vector<PixelTriangle>> by_band(static_cast<std::size_t>(bands));
  for (std::size_t i = 0; i < mesh_.triangles.size(); ++i) {
    PixelTriangle t{static_cast<std::uint32_t>(i), {}, {}, 0, 0, 0, 0};
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d& v = mesh_.vertices[mesh_.triangles[i][static_cast<std::size_t>(k)]];
      t.p[static_cast<std::size_t>(k)] = canvas.city_to_pixel(v.head<2>());
      t.z[static_cast<std::size_t>(k)] = v.z();
      lo = lo.cwiseMin(t.p[static_cast<std::size_t>(k)]);
      hi = hi.cwiseMax(t.p[static_cast<std::size_t>(k)]);
    }
    t.c0 = std::max(0, static_cast<int>(std::ceil(lo.x())));
    t.c1 = std::min(n - 1, static_cast<int>(std::floor(hi.x())));
    t.r0 = std::max(0, static_cast<int>(std::ceil(lo.y())));
    t.r1 = std::min(n - 1, static_cast<int>(std::floor(hi.y())));
    if (t.c0 > t.c1 || t.r0 > t.r1) continue;
    for (int b = t.r0 / kTile; b <= t.r1 / kTile; ++b) by_band[static_cast<std::size_t>(b)].push_back(t);
  }
  oneapi::tbb::parallel_for(0, bands, [&](int band) {
    const int rb0 = band * kTile, rb1 = std::min(n - 1, rb0 + kTile - 1);
    for (const PixelTriangle& t : by_band[static_cast<std::size_t>(band)]) {
      const Eigen::Vector2d e1 = t.p[1] - t.p[0], e2 = t.p[2] - t.p[0];
      const double area = e1.x() * e2.y() - e1.y() * e2.x();
      if (std::abs(area) < 1e-12) continue;
      const double eps = 1e-9 * std::abs(area);
      for (int r = std::max(t.r0, rb0); r <= std::min(t.r1, rb1); ++r) {
        auto* zrow = table.z.ptr<float>(r);
        auto* trow = table.tri.ptr<std::int32_t>(r);
        for (int c = t.c0; c <= t.c1; ++c) {
          if (trow[c] != -1) continue;
          const Eigen::Vector2d q = Eigen::Vector2d(c, r) - t.p[0];
          const double a1 = (q.x() * e2.y() - q.y() * e2.x()) / area;
          const double a2 = (e1.x() * q.y() - e1.y() * q.x()) / area;
          const double a0 = 1.0 - a1 - a2;
          if (a0 * std::abs(area) < -eps || a1 * std::abs(area) < -eps || a2 * std::abs(area) < -eps)
            continue;
          const double z = a0 * t.z[0] + a1 * t.z[1] + a2 * t.z[2];
          trow[c] = static_cast<std::int32_t>(t.index);
          if (raster_ != nullptr) {
            const Eigen::Vector2d xy = canvas.pixel_centre_to_city(c, r);
            if (!raster_->is_ground({xy.x(), xy.y(), z}, options_.ground_filter_threshold_m)) continue;
          }
          zrow[c] = static_cast<float>(z);
        }
      }
    }
  });
  return table;
}

void InverseProjector::render(const BevCanvas& canvas, const std::vector<const CameraImage*>& images,
                              cv::Mat& rgb, cv::Mat& valid) const {
  const int n = canvas.size_px();
  rgb = cv::Mat(n, n, CV_8UC3, cv::Scalar(0, 0, 0));
  valid = cv::Mat(n, n, CV_8U, cv::Scalar(kValidNever));
  const HeightTable table = height_table(canvas);
  std::vector<View> views;
  views.reserve(images.size());
  for (const CameraImage* image : images) views.push_back(make_view(*image, scene_));
  const int tiles = (n + kTile - 1) / kTile;
  oneapi::tbb::parallel_for(0, tiles * tiles, [&](int tile) {
    TileBox box;
    box.c0 = (tile % tiles) * kTile;
    box.r0 = (tile / tiles) * kTile;
    box.c1 = std::min(n, box.c0 + kTile);
    box.r1 = std::min(n, box.r0 + kTile);
    float zmin = std::numeric_limits<float>::infinity(), zmax = -zmin;
    for (int r = box.r0; r < box.r1; ++r)
      for (int c = box.c0; c < box.c1; ++c) {
        const float z = table.z.at<float>(r, c);
        if (std::isnan(z)) continue;
        zmin = std::min(zmin, z);
        zmax = std::max(zmax, z);
      }
    if (!(zmin <= zmax)) return;  // no ground in this tile
    const Eigen::Vector2d a = canvas.pixel_centre_to_city(box.c0, box.r1 - 1);
    const Eigen::Vector2d b = canvas.pixel_centre_to_city(box.c1 - 1, box.r0);
    box.lo = Eigen::Vector3d(std::min(a.x(), b.x()), std::min(a.y(), b.y()), zmin);
    box.hi = Eigen::Vector3d(std::max(a.x(), b.x()), std::max(a.y(), b.y()), zmax);
    const int tw = box.c1 - box.c0;
    std::vector<ObservationKey> best(static_cast<std::size_t>(tw * (box.r1 - box.r0)), kNoObservation);
    std::vector<cv::Vec3b> colour(best.size());
    std::vector<Candidate> candidates;
    std::vector<char> visible;
    // Nearest cameras first: their views usually win, so later views rarely beat the current
    // best and need no occlusion ray. The order never changes the result (the key is a total
    // order), only the work; ties by index keep it deterministic anyway.
    const Eigen::Vector3d tile_centre = 0.5 * (box.lo + box.hi);
    std::vector<std::pair<double, std::size_t>> order;
    order.reserve(views.size());
    for (std::size_t i = 0; i < views.size(); ++i)
      if (!culled(box, views[i], options_))
        order.emplace_back((views[i].centre - tile_centre).squaredNorm(), i);
    std::sort(order.begin(), order.end());
    // The worst current best over the tile's ground pixels: a view whose best possible key in the
    // tile (footprint >= nearest distance / f, as |cos| <= 1) cannot beat it is skipped whole.
    auto worst_best = [&] {
      ObservationKey worst = 0;
      for (int r = box.r0; r < box.r1; ++r)
        for (int c = box.c0; c < box.c1; ++c)
          if (!std::isnan(table.z.at<float>(r, c)))
            worst = std::max(worst, best[static_cast<std::size_t>((r - box.r0) * tw + (c - box.c0))]);
      return worst;
    };
    ObservationKey worst = kNoObservation;
    for (const auto& [distance, view_index] : order) {
      const View& view = views[view_index];
      const double nearest = (view.centre.cwiseMax(box.lo).cwiseMin(box.hi) - view.centre).norm();
      const ObservationKey bound =
          observation_key(quantise_footprint(pixel_footprint_m(nearest, 1.0, view.focal)),
                          view.image->sequence, view.image->camera_index);
      if (bound >= worst) continue;
      candidates.clear();
      const cv::Mat& mask = view.image->mask;
      for (int r = box.r0; r < box.r1; ++r)
        for (int c = box.c0; c < box.c1; ++c) {
          const float z = table.z.at<float>(r, c);
          if (std::isnan(z)) continue;
          const Eigen::Vector2d xy = canvas.pixel_centre_to_city(c, r);
          const Eigen::Vector3d delta = Eigen::Vector3d(xy.x(), xy.y(), z) - view.centre;
          // Cheapest rejections first: behind the camera, outside the image, then the range.
          const Eigen::Vector3d p = view.cam_R_city * delta;
          if (p.z() <= 0.0) continue;
          const double inv_z = 1.0 / p.z();
          const double u = view.fx * p.x() * inv_z + view.cx, v = view.fy * p.y() * inv_z + view.cy;
          if (!(u >= 0.0 && u <= view.width - 1 && v >= 0.0 && v <= view.height - 1)) continue;
          const double d = delta.norm();
          if (d > options_.max_range_m || d < options_.min_range_m) continue;
          const int u0 = static_cast<int>(u), v0 = static_cast<int>(v);
          if (masked_around(mask, u0, v0, std::min(u0 + 1, view.width - 1),
                            std::min(v0 + 1, view.height - 1)))
            continue;
          const Eigen::Vector3f dir = (delta / d).cast<float>();
          const auto prim = static_cast<std::uint32_t>(table.tri.at<std::int32_t>(r, c));
          if (!scene_.front_facing(prim, dir)) continue;
          const double cos_incidence = std::abs(scene_.normal(prim).dot(dir));
          const ObservationKey key =
              observation_key(quantise_footprint(pixel_footprint_m(d, cos_incidence, view.focal)),
                              view.image->sequence, view.image->camera_index);
          const int index = (r - box.r0) * tw + (c - box.c0);
          if (key >= best[static_cast<std::size_t>(index)]) continue;
          candidates.push_back({index, dir, static_cast<float>(d), u, v, key});
        }
      test_visibility(scene_, view, options_, candidates, visible);
      for (std::size_t i = 0; i < candidates.size(); ++i) {
        if (visible[i] == 0) continue;
        const Candidate& cand = candidates[i];
        best[static_cast<std::size_t>(cand.index)] = cand.key;
        colour[static_cast<std::size_t>(cand.index)] = bilinear(view.image->rgb, cand.u, cand.v);
      }
      if (!candidates.empty()) worst = worst_best();
    }
    for (int r = box.r0; r < box.r1; ++r)
      for (int c = box.c0; c < box.c1; ++c) {
        const auto index = static_cast<std::size_t>((r - box.r0) * tw + (c - box.c0));
        if (best[index] == kNoObservation) continue;
        rgb.at<cv::Vec3b>(r, c) = colour[index];
        valid.at<std::uint8_t>(r, c) = kValidObserved;
      }
  });
}

}  // namespace tbv
