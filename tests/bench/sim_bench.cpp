// Simulation cost per camera image (render only, no JPEG) in the procedural town.
//
// BM_RingDriveCached: what tbv-simulate does. The ego drives east at 10 m/s; every iteration
// is one 20 Hz timestamp rendering all 7 ring cameras into one shared texture cache (reset
// every 120 frames = 60 m, outside the timing). Counters: wall ms per front-centre image
// (1550x2048) and per side image (1024x775), averaged over iterations, and the same as process
// CPU time (*_cpu_ms, all threads): on a shared machine wall time varies with the load, CPU time
// much less.
// BM_RingCastOnly: the ray casting (Embree) alone, same drive, CPU ns per pixel.
// BM_RenderFrontCenterAnalytic / BM_RenderSideLeftAnalytic: the per-pixel analytic texture
// (the old path) for comparison.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <memory>
#include <vector>

#include "sim/camera_simulator.h"
#include "sim/ground_surface.h"
#include "sim/procedural_town.h"
#include "sim/sensor_rig.h"
#include "sim/sim_scene.h"
#include "sim/texture_cache.h"
#include "sim/world_texture.h"

namespace {

struct World {
  tbv::sim::Town town = tbv::sim::build_procedural_town({}, 1);
  tbv::sim::AnalyticGround ground{town.ground};
  tbv::sim::HeightGrid grid = tbv::sim::sample_analytic(ground, 1000, 2000, 1000, 2080, 1340, 2320);
  tbv::sim::SimScene scene{grid, town.boxes};
  tbv::sim::WorldTexture texture = [this] {
    std::vector<tbv::Polyline2> rings;
    for (const auto& d : town.map.drivable_areas) rings.push_back(tbv::to_xy(d.boundary));
    return tbv::sim::WorldTexture({}, rings, tbv::sim::paint_from_map(town.map, {}));
  }();
  tbv::sim::SensorRig rig = tbv::sim::procedural_rig();

  /// Ego on the west arm's eastbound inner lane, `frame` 20 Hz steps at 10 m/s from x = 1120.
  tbv::SE3 pose(int frame) const {
    const double x = 1120.0 + 0.5 * frame, y = 2198.25;
    return tbv::SE3(Eigen::Matrix3d::Identity(), Eigen::Vector3d(x, y, ground.height(x, y) + 0.33));
  }
};

World& world() {
  static World w;
  return w;
}

constexpr int kFramesPerDrive = 120;

/// CPU time of the whole process (every thread), ms.
double process_cpu_ms() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

void BM_RingDriveCached(benchmark::State& state) {
  World& w = world();
  std::unique_ptr<tbv::sim::TextureCache> cache;
  double front_ms = 0, side_ms = 0, front_cpu = 0, side_cpu = 0;
  std::size_t peak = 0;
  int frame = 0;
  for (auto _ : state) {
    if (frame % kFramesPerDrive == 0) {
      state.PauseTiming();
      cache = std::make_unique<tbv::sim::TextureCache>(w.texture);
      state.ResumeTiming();
    }
    const tbv::SE3 pose = w.pose(frame % kFramesPerDrive);
    for (const auto& cam : w.rig.cameras) {
      const double cpu0 = process_cpu_ms();
      const auto t0 = std::chrono::steady_clock::now();
      auto img = tbv::sim::render_camera(w.scene, *cache, cam, pose, {}, static_cast<std::uint64_t>(frame));
      benchmark::DoNotOptimize(img.data);
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      const bool front = cam.name == "ring_front_center";
      (front ? front_ms : side_ms) += ms;
      (front ? front_cpu : side_cpu) += process_cpu_ms() - cpu0;
    }
    peak = std::max(peak, cache->bytes());
    ++frame;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["front_ms"] = front_ms / n;
  state.counters["side_ms"] = side_ms / (6 * n);
  state.counters["avg_ms"] = (front_ms + side_ms) / (7 * n);
  state.counters["front_cpu_ms"] = front_cpu / n;
  state.counters["side_cpu_ms"] = side_cpu / (6 * n);
  state.counters["avg_cpu_ms"] = (front_cpu + side_cpu) / (7 * n);
  state.counters["cache_MB"] = static_cast<double>(peak) / (1 << 20);
}

void render_analytic(benchmark::State& state, const char* camera) {
  World& w = world();
  const auto* cam = w.rig.find_camera(camera);
  int frame = 0;
  double total_ms = 0, total_cpu = 0;
  for (auto _ : state) {
    const double cpu0 = process_cpu_ms();
    const auto t0 = std::chrono::steady_clock::now();
    auto img = tbv::sim::render_camera(w.scene, w.texture, *cam, w.pose(frame++ % kFramesPerDrive), {}, 1);
    benchmark::DoNotOptimize(img.data);
    total_ms += std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    total_cpu += process_cpu_ms() - cpu0;
  }
  state.counters["ms_per_image"] = total_ms / static_cast<double>(state.iterations());
  state.counters["cpu_ms_per_image"] = total_cpu / static_cast<double>(state.iterations());
}

/// Ray casting alone: SimScene::cast16 over every pixel of the 7 ring cameras (16x1 packets as the renderer,
/// one thread), rays aimed outside the timing. The Embree share of a camera image. Counter:
/// CPU ns per pixel (sky packets included: they cost almost nothing).
void BM_RingCastOnly(benchmark::State& state) {
  World& w = world();
  struct Packet {
    alignas(64) float dx[16], dy[16], dz[16];
  };
  const bool valid[16] = {true, true, true, true, true, true, true, true,
                          true, true, true, true, true, true, true, true};
  std::vector<std::vector<Packet>> packets(w.rig.cameras.size());
  std::vector<Eigen::Vector3d> origins(w.rig.cameras.size());
  tbv::sim::SimScene::Hits16 hits;
  int frame = 0;
  double cpu = 0, pixels = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const tbv::SE3 pose = w.pose(frame++ % kFramesPerDrive);
    for (std::size_t c = 0; c < w.rig.cameras.size(); ++c) {
      const auto& cam = w.rig.cameras[c];
      const tbv::SE3 city_SE3_cam = pose * cam.ego_SE3_cam;
      const Eigen::Matrix3d R = city_SE3_cam.rotation();
      origins[c] = city_SE3_cam.translation();
      packets[c].clear();
      for (int py = 0; py < cam.height; ++py)
        for (int px = 0; px < cam.width; px += 16) {
          Packet& p = packets[c].emplace_back();
          for (int i = 0; i < 16; ++i) {
            const int u = std::min(px + i, cam.width - 1), v = py;
            const Eigen::Vector3d d =
                (R * Eigen::Vector3d((u - cam.cx) / cam.fx, (v - cam.cy) / cam.fy, 1)).normalized();
            p.dx[i] = static_cast<float>(d.x());
            p.dy[i] = static_cast<float>(d.y());
            p.dz[i] = static_cast<float>(d.z());
          }
        }
      pixels += static_cast<double>(cam.width) * cam.height;
    }
    state.ResumeTiming();
    const double cpu0 = process_cpu_ms();
    for (std::size_t c = 0; c < packets.size(); ++c)
      for (const Packet& p : packets[c]) {
        w.scene.cast16(origins[c], p.dx, p.dy, p.dz, valid, 1000.0f, hits);
        benchmark::DoNotOptimize(hits.t[0]);
      }
    cpu += process_cpu_ms() - cpu0;
  }
  state.counters["cpu_ns_per_px"] = cpu * 1e6 / pixels;
}

void BM_RenderFrontCenterAnalytic(benchmark::State& s) {
  render_analytic(s, "ring_front_center");
}
void BM_RenderSideLeftAnalytic(benchmark::State& s) {
  render_analytic(s, "ring_side_left");
}
// 120 timestamps = one full 6 s drive from an empty cache (840 images, like a default log).
BENCHMARK(BM_RingDriveCached)->Unit(benchmark::kMillisecond)->Iterations(kFramesPerDrive)->UseRealTime();
BENCHMARK(BM_RingCastOnly)->Unit(benchmark::kMillisecond)->Iterations(20)->UseRealTime();
BENCHMARK(BM_RenderFrontCenterAnalytic)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RenderSideLeftAnalytic)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace
