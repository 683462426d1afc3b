// Orthoimage cost per frame on TbV-sized synthetic input, with the floors measured in the same run.
//
//   BM_OrthoFrame/<mode>/<threads>: one steady-state frame = decode the 7 new JPEGs (1550x2048 +
//     6 x 1024x775, q75), add them to the ring buffers (raycast: cast them), render from the 10
//     buffered casts per camera (70 images), fill holes, encode the JPEG + valid PNG. Counters are
//     ms per frame of each phase.
//   BM_DecodeFloor/<threads>: decoding the same 7 JPEGs alone (tjDecompress2 via image_io).
//   BM_EmbreeFloor/<threads>: Embree coherent rtcIntersect16 4x4 packets of the same 7 images'
//     rays alone (no hit processing).
// The mesh is a 50 x 50 m synthetic ground (1 m cells, +-0.1 m undulation) around a city point;
// the casts are 0.5 m apart (the warm-up case: all 70 images overlap the frame, the worst case
// for aggregation).
#include <benchmark/benchmark.h>
#include <embree3/rtcore.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "formats/image_io.h"
#include "ortho/embree_scene.h"
#include "ortho/ortho_renderer.h"

namespace tbv {
namespace {

const Eigen::Vector3d kCentre(5000.0, 2000.0, 20.0);

TriangleMesh synthetic_mesh() {
  TriangleMesh mesh;
  const int n = 50;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = kCentre.x() - 25 + i, y = kCentre.y() - 25 + j;
      mesh.vertices.emplace_back(x, y, kCentre.z() + 0.1 * std::sin(0.3 * x) * std::cos(0.2 * y));
    }
  auto id = [&](int i, int j) { return static_cast<std::uint32_t>(j * (n + 1) + i); };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      mesh.triangles.push_back({id(i, j), id(i + 1, j), id(i, j + 1)});
      mesh.triangles.push_back({id(i, j + 1), id(i + 1, j), id(i + 1, j + 1)});
    }
  return mesh;
}

PinholeCamera rig_camera(const std::string& name, double yaw_deg) {
  const bool front = name == "ring_front_center";
  const int w = front ? 1550 : 1024, h = front ? 2048 : 775;
  const double f = front ? 1686.2 : 842.0;
  const double pitch = 2.0 * M_PI / 180.0, yaw = yaw_deg * M_PI / 180.0;
  const Eigen::Vector3d z(std::cos(pitch), 0.0, -std::sin(pitch)), x(0.0, -1.0, 0.0);
  Eigen::Matrix3d R;
  R.col(0) = x;
  R.col(1) = z.cross(x);
  R.col(2) = z;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return PinholeCamera(name, w, h, f, f, 0.5 * w - 3.7, 0.5 * h + 4.5,
                       SE3(Rz * R, Rz * Eigen::Vector3d(1.2, 0.0, 1.4)));
}

struct Rig {
  TriangleMesh mesh = synthetic_mesh();
  std::vector<PinholeCamera> cameras;
  std::vector<std::string> jpegs;  // one per camera
  Rig() {
    const std::vector<std::pair<std::string, double>> rig{{"ring_rear_left", 153},   {"ring_side_left", 99},
                                                          {"ring_front_left", 45},   {"ring_front_center", 0},
                                                          {"ring_front_right", -45}, {"ring_side_right", -99},
                                                          {"ring_rear_right", -153}};
    cv::RNG rng(12345);
    for (const auto& [name, yaw] : rig) {
      cameras.push_back(rig_camera(name, yaw));
      cv::Mat noise(cameras.back().height(), cameras.back().width(), CV_8UC3);
      rng.fill(noise, cv::RNG::NORMAL, cv::Scalar(110, 110, 110), cv::Scalar(40, 40, 40));
      cv::GaussianBlur(noise, noise, cv::Size(0, 0), 1.2);  // photo-like spectrum: ~0.3-0.6 bit/px at q75
      jpegs.push_back(image::encode_jpeg(noise, 75));
    }
  }
  SE3 pose(int cast) const {
    return SE3(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitZ()).toRotationMatrix(),
               kCentre + Eigen::Vector3d(0.5 * (cast % 10) - 2.5, 0.3, 0.33));
  }
};

const Rig& rig() {
  static const Rig r;
  return r;
}

std::vector<cv::Mat> decode_all(const Rig& r) {
  std::vector<cv::Mat> out(r.jpegs.size());
  oneapi::tbb::parallel_for(std::size_t{0}, r.jpegs.size(),
                            [&](std::size_t k) { out[k] = image::decode_jpeg(r.jpegs[k], "bench"); });
  return out;
}

void add_cast(OrthoImageRenderer& renderer, const Rig& r, std::vector<cv::Mat> images, int cast) {
  for (std::size_t k = 0; k < images.size(); ++k) {
    CameraImage image;
    image.camera_index = static_cast<int>(k);
    image.sequence = static_cast<std::uint32_t>(cast + 1);
    image.camera = r.cameras[k];
    image.city_SE3_ego = r.pose(cast);
    image.rgb = std::move(images[k]);
    renderer.add_image(std::move(image));
  }
}

void BM_OrthoFrame(benchmark::State& state, OrthoMode mode) {
  oneapi::tbb::global_control threads(oneapi::tbb::global_control::max_allowed_parallelism,
                                      static_cast<std::size_t>(state.range(0)));
  const Rig& r = rig();
  OrthoOptions options;
  options.mode = mode;
  options.ground_filter = false;
  OrthoImageRenderer renderer(r.mesh, options, BevCanvasSpec{});
  int cast = 0;
  for (; cast < 9; ++cast) add_cast(renderer, r, decode_all(r), cast);
  renderer.times() = {};
  std::size_t frames = 0;
  double valid = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<cv::Mat> images = decode_all(r);
    renderer.times().decode_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    add_cast(renderer, r, std::move(images), cast++);
    const OrthoImage ortho = renderer.render(r.pose(cast - 1).translation().head<2>());
    const auto t1 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(image::encode_jpeg(ortho.rgb, 90));
    benchmark::DoNotOptimize(image::encode_png(ortho.valid, 1));  // as the stage
    renderer.times().encode_ms +=
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();
    valid += ortho.valid_fraction();
    ++frames;
  }
  const PhaseTimes& t = renderer.times();
  const double n = static_cast<double>(frames);
  state.counters["decode_ms"] = t.decode_ms / n;
  state.counters["cast_ms"] = t.cast_ms / n;
  state.counters["aggregate_ms"] = t.aggregate_ms / n;
  state.counters["fill_ms"] = t.fill_ms / n;
  state.counters["encode_ms"] = t.encode_ms / n;
  state.counters["valid_pct"] = 100.0 * valid / n;
  state.counters["buffer_MB"] = static_cast<double>(renderer.buffered_bytes()) / 1e6;
}

void BM_DecodeFloor(benchmark::State& state) {
  std::size_t bytes = 0;
  for (const std::string& jpeg : rig().jpegs) bytes += jpeg.size();
  state.counters["jpeg_KB_per_frame"] = static_cast<double>(bytes) / 1e3;
  oneapi::tbb::global_control threads(oneapi::tbb::global_control::max_allowed_parallelism,
                                      static_cast<std::size_t>(state.range(0)));
  const Rig& r = rig();
  for (auto _ : state) benchmark::DoNotOptimize(decode_all(r));
}

void BM_EmbreeFloor(benchmark::State& state) {
  oneapi::tbb::global_control threads(oneapi::tbb::global_control::max_allowed_parallelism,
                                      static_cast<std::size_t>(state.range(0)));
  const Rig& r = rig();
  const EmbreeScene scene(r.mesh);
  std::size_t rays = 0;
  for (auto _ : state) {
    for (const PinholeCamera& camera : r.cameras) {
      const SE3 city_SE3_cam = r.pose(0) * camera.ego_SE3_camera();
      const Eigen::Matrix3f R = city_SE3_cam.rotation().cast<float>();
      const Eigen::Vector3f o = scene.to_local(city_SE3_cam.translation());
      const int tiles_x = (camera.width() + 31) / 32, tiles_y = (camera.height() + 31) / 32;
      oneapi::tbb::parallel_for(0, tiles_x * tiles_y, [&](int t) {
        const int c0 = (t % tiles_x) * 32, r0 = (t / tiles_x) * 32;
        for (int row = r0; row < std::min(r0 + 32, camera.height()); row += 4)
          for (int col = c0; col < std::min(c0 + 32, camera.width()); col += 4) {
            alignas(64) int valid[16];
            alignas(64) RTCRayHit16 rh;
            for (int k = 0; k < 16; ++k) {
              const int i = col + k % 4, j = row + k / 4;
              valid[k] = (i < camera.width() && j < camera.height()) ? -1 : 0;
              const Eigen::Vector3f d =
                  R * camera.pixel_ray(std::min(i, camera.width() - 1), std::min(j, camera.height() - 1))
                          .cast<float>();
              rh.ray.org_x[k] = o.x();
              rh.ray.org_y[k] = o.y();
              rh.ray.org_z[k] = o.z();
              rh.ray.dir_x[k] = d.x();
              rh.ray.dir_y[k] = d.y();
              rh.ray.dir_z[k] = d.z();
              rh.ray.tnear[k] = 0.01f;
              rh.ray.tfar[k] = 25.0f;
              rh.ray.mask[k] = 0xFFFFFFFFu;
              rh.ray.flags[k] = 0;
              rh.ray.time[k] = 0.0f;
              rh.hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
            }
            RTCIntersectContext context;
            rtcInitIntersectContext(&context);
            context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
            rtcIntersect16(valid, scene.handle(), &context, &rh);
            benchmark::DoNotOptimize(rh.ray.tfar[0]);
          }
      });
      rays += static_cast<std::size_t>(camera.width()) * static_cast<std::size_t>(camera.height());
    }
  }
  state.counters["Mrays_per_s"] =
      benchmark::Counter(static_cast<double>(rays) / 1e6, benchmark::Counter::kIsRate);
}

BENCHMARK_CAPTURE(BM_OrthoFrame, raycast, OrthoMode::raycast)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(5);
BENCHMARK_CAPTURE(BM_OrthoFrame, inverse, OrthoMode::inverse)
    ->Arg(1)
    ->Arg(2)
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime()
    ->Iterations(3);
BENCHMARK(BM_DecodeFloor)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_EmbreeFloor)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
}  // namespace tbv
