// Geometry of the simulator: camera model, ray casting on the true surface, LiDAR ranges.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/camera_simulator.h"
#include "sim/ground_surface.h"
#include "sim/lidar_simulator.h"
#include "sim/procedural_town.h"
#include "sim/sensor_rig.h"
#include "sim/sim_scene.h"
#include "sim/texture_cache.h"
#include "sim/world_texture.h"

namespace tbv::sim {
namespace {

HeightGrid flat_grid(double z, double x0, double y0, std::size_t n) {
  HeightGrid g;
  g.x0 = x0;
  g.y0 = y0;
  g.res = 0.3;
  g.rows = g.cols = n;
  g.z.assign(n * n, static_cast<float>(z));
  return g;
}

SE3 level_pose(double x, double y, double z, double yaw) {
  return SE3(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix(), Eigen::Vector3d(x, y, z));
}

CameraRenderOptions clean_render() {
  CameraRenderOptions o;
  o.noise_sigma = 0;
  o.gain_jitter = 0;
  o.draw_body = false;
  o.haze_distance_m = 1e12;
  o.sky_horizon = o.sky_zenith = Rgb(0, 0, 0);  // only the painted square is bright
  return o;
}

TEST(SimCamera, PaintedSquareCentroidLandsOnItsPinholeProjection) {
  // Flat ground at z = 40, a 0.3 m white square 9 m ahead and 1.2 m left of the ego.
  const SimScene scene(flat_grid(40.0, 1150, 2150, 400), {});
  const SE3 pose = level_pose(1200.0, 2200.0, 40.33, 0.3);
  const Eigen::Vector3d centre_city = pose * Eigen::Vector3d(11.0, 1.2, -0.33);
  PaintSet paint;
  const double h = 0.15;
  paint.polygons.push_back(
      {{centre_city.head<2>() + Eigen::Vector2d(-h, -h), centre_city.head<2>() + Eigen::Vector2d(h, -h),
        centre_city.head<2>() + Eigen::Vector2d(h, h), centre_city.head<2>() + Eigen::Vector2d(-h, h)},
       Rgb(255, 255, 255),
       "test"});
  TextureParams tp;
  tp.noise_amplitude = 0;
  tp.asphalt = tp.grass = tp.sidewalk = tp.kerb = Rgb(0, 0, 0);
  const WorldTexture tex(tp, {}, paint);
  const SensorRig rig = procedural_rig();
  const SimCamera& cam = *rig.find_camera("ring_front_center");
  // Both ground paths: analytic per pixel and the pre-filtered texture cache tbv-simulate uses.
  const TextureCache cache(tex);
  for (const bool cached : {false, true}) {
    SCOPED_TRACE(cached ? "texture cache" : "analytic");
    const cv::Mat img = cached ? render_camera(scene, cache, cam, pose, clean_render(), 0)
                               : render_camera(scene, tex, cam, pose, clean_render(), 0);
    // Intensity-weighted centroid of the bright pixels; pixel (u, v) is centred at K coordinate
    // (u, v) (geometry/pinhole_camera.h), so the centroid is directly a K coordinate.
    double su = 0, sv = 0, sw = 0;
    for (int v = 0; v < img.rows; ++v)
      for (int u = 0; u < img.cols; ++u) {
        const double w = img.at<cv::Vec3b>(v, u)[0];
        if (w < 20) continue;
        su += w * u;
        sv += w * v;
        sw += w;
      }
    ASSERT_GT(sw, 255.0 * 20);
    double u_exp = 0, v_exp = 0;
    ASSERT_TRUE(cam.project_ego(pose.inverse() * centre_city, u_exp, v_exp));
    EXPECT_NEAR(su / sw, u_exp, 0.35);
    EXPECT_NEAR(sv / sw, v_exp, 0.35);
  }
  // The principal point is not the image centre: a pipeline using W/2, H/2 would be off.
  EXPECT_GT(std::abs(cam.cx - cam.width / 2.0) + std::abs(cam.cy - cam.height / 2.0), 5.0);
}

TEST(SimScene, RayHitsLieOnTheAnalyticSurface) {
  const Town town = build_procedural_town(TownParams{}, 7);
  const AnalyticGround ground(town.ground);
  const HeightGrid grid = sample_analytic(ground, 1100.0, 2100.0, 1140, 2140, 1260, 2260);
  const SimScene scene(grid, {});
  double worst = 0;
  int hits = 0;
  for (int i = 0; i < 400; ++i) {
    const double x = 1160 + (i % 20) * 4.1, y = 2160 + (i / 20) * 3.9;
    const Eigen::Vector3d origin(x, y, ground.height(x, y) + 1.6);
    const double az = i * 0.7, el = -0.1 - 0.04 * (i % 17);
    const Eigen::Vector3d dir(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    const RayHit h = scene.cast(origin, dir, 200.0);
    if (!h.hit) continue;
    ++hits;
    worst = std::max(worst, std::abs(h.point.z() - ground.height(h.point.x(), h.point.y())));
    EXPECT_GT(h.normal.z(), 0.98);
  }
  EXPECT_GT(hits, 350);
  EXPECT_LT(worst, 1e-3);
}

TEST(SimScene, RaysThroughSharedEdgesAndVerticesNeverSlipThrough) {
  // The true ground is closed inside the grid, so a ray aimed down at any point of it must hit
  // it there. Rays aimed exactly at the grid's vertices and at the midpoints of its edges and
  // diagonals are the ones Embree's (not watertight) triangle test lets through, about 8 % of
  // them here; they would be single sky-coloured pixels on the road. SimScene re-casts them
  // (sim_scene.h), so none is lost, as packets or as single rays, and each hit is where it was
  // aimed.
  const Town town = build_procedural_town(TownParams{}, 7);
  const AnalyticGround ground(town.ground);
  const HeightGrid grid = sample_analytic(ground, 1100.0, 2100.0, 1140, 2140, 1260, 2260);
  const SimScene scene(grid, {});
  const Eigen::Vector3d origin(1200.05, 2200.1, ground.height(1200.05, 2200.1) + 1.7);
  const double at[3][2] = {{0, 0}, {0.5, 0}, {0.5, 0.5}};  // vertex, edge and diagonal midpoints
  int packet_misses = 0, single_misses = 0, rays = 0, lane = 0;
  double worst = 0;
  alignas(64) float dx[16], dy[16], dz[16];
  float target_t[16];
  bool valid[16];
  SimScene::Hits16 hits;
  for (std::size_t r = 60; r < 260; ++r)
    for (std::size_t c = 60; c < 260; ++c)
      for (const auto& f : at) {
        const Eigen::Vector2d q0 = grid.vertex_xy(r, c), q1 = grid.vertex_xy(r + 1, c + 1);
        const double z = f[0] == 0   ? grid.at(r, c)
                         : f[1] == 0 ? 0.5 * (grid.at(r, c) + grid.at(r, c + 1))
                                     : 0.5 * (grid.at(r, c) + grid.at(r + 1, c + 1));
        const Eigen::Vector3d target(q0.x() + f[0] * (q1.x() - q0.x()), q0.y() + f[1] * (q1.y() - q0.y()), z);
        const Eigen::Vector3d d = (target - origin).normalized();
        const RayHit single = scene.cast(origin, d, 500.0);
        single_misses += single.hit ? 0 : 1;
        if (single.hit) worst = std::max(worst, (single.point - target).norm());
        dx[lane] = static_cast<float>(d.x());
        dy[lane] = static_cast<float>(d.y());
        dz[lane] = static_cast<float>(d.z());
        target_t[lane] = static_cast<float>((target - origin).norm());
        valid[lane] = true;
        ++rays;
        if (++lane < 16) continue;
        scene.cast16(origin, dx, dy, dz, valid, 500.0f, hits);
        for (int i = 0; i < 16; ++i) {
          packet_misses += hits.hit[i] ? 0 : 1;
          if (hits.hit[i]) worst = std::max(worst, static_cast<double>(std::abs(hits.t[i] - target_t[i])));
        }
        lane = 0;
      }
  EXPECT_EQ(rays, 120000);
  EXPECT_GT(scene.slipped_rays_recast(), 10000u);  // of 240,000 casts: the repair is what holds
  EXPECT_EQ(packet_misses, 0);
  EXPECT_EQ(single_misses, 0);
  EXPECT_LT(worst, 2e-3);  // metres: a re-cast ray lands within the nudge of its target
}

TEST(SimScene, ClippedPacketsFindTheSameHitsAsSingleRays) {
  // cast16 clips every ray to the slab between the scene's lowest and highest vertex; rays
  // upwards, grazing and down onto the ground and a box must give what cast() gives unclipped.
  const HeightGrid grid = flat_grid(10.0, 0.0, 0.0, 400);  // 120 m square at z = 10
  SimBox box;
  box.min_corner = Eigen::Vector3d(30, 59, 10);
  box.max_corner = Eigen::Vector3d(34, 61, 11.5);
  const SimScene scene(grid, {box});
  const Eigen::Vector3d origin(20, 60, 11.2);  // below the box top: the slab contains the origin
  alignas(64) float dx[16], dy[16], dz[16];
  bool valid[16];
  for (int i = 0; i < 16; ++i) {
    const double el = 0.3 - 0.05 * i, az = 0.005 * i;  // +0.3 rad (sky), box, -0.45 rad (ground)
    const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
    dx[i] = static_cast<float>(d.x());
    dy[i] = static_cast<float>(d.y());
    dz[i] = static_cast<float>(d.z());
    valid[i] = i != 9;
  }
  SimScene::Hits16 hits;
  scene.cast16(origin, dx, dy, dz, valid, 1000.0f, hits);
  int box_hits = 0, ground_hits = 0;
  for (int i = 0; i < 16; ++i) {
    const RayHit single = scene.cast(origin, Eigen::Vector3d(dx[i], dy[i], dz[i]), 1000.0);
    ASSERT_EQ(hits.hit[i], valid[i] && single.hit) << i;
    if (!hits.hit[i]) continue;
    EXPECT_NEAR(hits.t[i], single.t, 1e-4) << i;
    EXPECT_EQ(hits.box[i], single.box) << i;
    (single.box >= 0 ? box_hits : ground_hits) += 1;
  }
  EXPECT_FALSE(hits.hit[0]);  // upwards, over the box
  EXPECT_EQ(box_hits, 3);     // elevations 0, -0.05, -0.1 rad meet the box's face at x = 30
  EXPECT_EQ(ground_hits, 6);  // -0.2 ... -0.45 rad
}

TEST(SimLidar, FlatGroundRangesMatchTheBeamGeometry) {
  const SimScene scene(flat_grid(40.0, 1000, 2000, 1400), {});  // 420 m square
  SensorRig rig = procedural_rig();
  rig.lidars.resize(1);  // up_lidar: at (1.35, 0, 1.64) in the ego frame, level
  const SE3 pose = level_pose(1210.0, 2210.0, 40.33, 0.0);
  LidarOptions o;
  o.azimuth_step_deg = 10.0;
  TextureParams tp;
  const WorldTexture tex(tp, {}, {});
  const auto pts = simulate_sweep(scene, tex, rig, pose, o, 1);
  const double sensor_h = 0.33 + 1.64;
  int expected_beams = 0;
  for (double el : rig.lidars[0].elevations_deg)
    if (el < 0 && sensor_h / std::tan(-el * M_PI / 180) / std::cos(el * M_PI / 180) <= o.max_range_m)
      ++expected_beams;
  ASSERT_EQ(pts.size(), static_cast<std::size_t>(36 * expected_beams));
  for (const auto& p : pts) {
    EXPECT_NEAR(p.z, -0.33, 1e-3);
    const double el = rig.lidars[0].elevations_deg[p.laser_number] * M_PI / 180;
    const double horizontal = std::hypot(p.x - 1.35, p.y);
    EXPECT_NEAR(horizontal, sensor_h / std::tan(-el), 2e-3 * horizontal + 1e-3);
  }
}

TEST(SimCamera, SensorNoiseHasTheConfiguredSigmaAndFollowsTheSeed) {
  // Nothing within range (the ground lies 1 km below), a uniform grey sky: every pixel is
  // round(100 + sigma * n) with n the unit sensor noise of that pixel and channel.
  const SimScene scene(flat_grid(-1000.0, 1150, 2150, 20), {});
  SimCamera cam;
  cam.name = "ring_side_left";
  cam.width = 320;
  cam.height = 240;
  cam.fx = cam.fy = 200;
  cam.cx = 160;
  cam.cy = 120;
  cam.ego_SE3_cam =
      SE3(Eigen::AngleAxisd(-M_PI / 2, Eigen::Vector3d::UnitX()).toRotationMatrix(), Eigen::Vector3d::Zero());
  CameraRenderOptions o;
  o.sky_horizon = o.sky_zenith = Rgb(100, 100, 100);
  o.gain_jitter = 0;
  o.noise_sigma = 4.0;
  o.max_range_m = 100.0;
  const WorldTexture texture({}, {}, {});
  const SE3 pose = level_pose(1153.0, 2153.0, 0.0, 0.0);
  const cv::Mat a = render_camera(scene, texture, cam, pose, o, 7);
  const cv::Mat again = render_camera(scene, texture, cam, pose, o, 7);
  const cv::Mat other = render_camera(scene, texture, cam, pose, o, 8);
  EXPECT_EQ(cv::norm(a, again, cv::NORM_INF), 0.0) << "same seed, same image";
  cv::Scalar mean, stddev;
  cv::meanStdDev(a.reshape(1), mean, stddev);
  EXPECT_NEAR(mean[0], 100.0, 0.1);
  EXPECT_NEAR(stddev[0], std::sqrt(4.0 * 4.0 + 1.0 / 12), 0.15) << "sigma plus rounding";
  // Another seed gives independent noise: the difference has sqrt(2) times the spread.
  cv::Mat diff;
  cv::subtract(a, other, diff, cv::noArray(), CV_32S);
  cv::meanStdDev(diff.reshape(1), mean, stddev);
  EXPECT_NEAR(stddev[0], std::sqrt(2.0) * 4.0, 0.25);
  // Neighbouring pixels and channels are independent too (no stripes, no shared channels).
  cv::Mat f;
  a.reshape(1).convertTo(f, CV_64F);
  f -= 100.0;
  const cv::Mat left = f.colRange(0, f.cols - 3), right = f.colRange(3, f.cols),
                next_channel = f.colRange(1, f.cols - 2);
  const double var = f.dot(f) / static_cast<double>(f.total());
  EXPECT_LT(std::abs(left.dot(right) / static_cast<double>(left.total()) / var), 0.03);
  EXPECT_LT(std::abs(left.dot(next_channel) / static_cast<double>(left.total()) / var), 0.03);
}

TEST(SimRig, TbvSizesRowsAndTimingPhases) {
  const SensorRig rig = procedural_rig();
  ASSERT_EQ(rig.cameras.size(), 7u);
  for (const auto& c : rig.cameras) {
    if (c.name == "ring_front_center") {
      EXPECT_EQ(c.width, 1550);
      EXPECT_EQ(c.height, 2048);
    } else {
      EXPECT_EQ(c.width, 1024);
      EXPECT_EQ(c.height, 775);
      EXPECT_NEAR(c.fx, 842.0, 3.0);
    }
    // Optical axis yaw: the third rotation column.
    const Eigen::Vector3d d = c.ego_SE3_cam.rotation().col(2);
    const double yaw = std::atan2(d.y(), d.x()) * 180 / M_PI;
    if (c.name == "ring_side_left") {
      EXPECT_NEAR(yaw, 99.2, 0.01);
    }
    if (c.name == "ring_rear_right") {
      EXPECT_NEAR(yaw, -152.8, 0.01);
    }
  }
  const auto s = make_schedule(315966000000000000, 1.0, rig, 20.0, 10.0, 5);
  EXPECT_EQ(s.lidar.size(), 10u);
  for (auto ts : s.lidar) EXPECT_EQ(ts % 1000, 0);
  EXPECT_EQ(s.cameras.at("ring_front_center").size(), 20u);
  EXPECT_EQ(s.all.size(), 10u + 7u * 20u);
}

}  // namespace
}  // namespace tbv::sim
