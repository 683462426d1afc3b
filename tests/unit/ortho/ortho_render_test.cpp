// Whole-frame rendering in both modes: a known ground point gets its known image colour, the
// nearer view wins, the output does not depend on the thread count.
#include <gtest/gtest.h>
#include <oneapi/tbb/global_control.h>

#include <cmath>
#include <vector>

#include "ortho/hole_fill.h"
#include "ortho/inverse_projection.h"
#include "ortho/ortho_renderer.h"
#include "ortho_fixture.h"

namespace tbv {
namespace {

using namespace ortho_test;

/// The city point on the plane z = kEgo.z() seen through image point (u, v).
Eigen::Vector3d ground_point(const CameraImage& image, double u, double v) {
  const SE3 city_SE3_cam = image.city_SE3_camera();
  const Eigen::Vector3d o = city_SE3_cam.translation();
  const Eigen::Vector3d d = city_SE3_cam.rotate(image.camera.ray_camera(u, v));
  return o + d * ((kEgo.z() - o.z()) / d.z());
}

cv::Vec3b bev_colour(const OrthoImage& ortho, const BevCanvas& canvas, const Eigen::Vector3d& p,
                     std::uint8_t* valid) {
  const cv::Point px = BevCanvas::pixel_index(canvas.city_to_pixel(p.head<2>()));
  *valid = ortho.valid.at<std::uint8_t>(px.y, px.x);
  return ortho.rgb.at<cv::Vec3b>(px.y, px.x);
}

class OrthoRenderModes : public ::testing::TestWithParam<OrthoMode> {};

TEST_P(OrthoRenderModes, KnownGroundPointGetsItsImageColour) {
  // Sharp enough (3-8 mm per pixel on the ground) that forward casting leaves no gaps there.
  const PinholeCamera camera = make_camera(640, 480, 800.0);
  const CameraImage image = make_image(camera, ego_pose(kEgo, 10.0), quadrants(camera));
  OrthoImageRenderer renderer(flat_ground(), options(GetParam()), small_spec());
  renderer.add_image(image);
  const OrthoImage ortho = renderer.render(kEgo.head<2>());
  const BevCanvas canvas(kEgo.head<2>(), small_spec());
  struct Probe {
    double du, dv;
  };
  for (const Probe probe : {Probe{30, 20}, Probe{-30, 20}, Probe{40, -8}, Probe{-50, -6}}) {
    const double u = camera.cx() + probe.du, v = camera.cy() + probe.dv;
    std::uint8_t valid = 0;
    const cv::Vec3b got = bev_colour(ortho, canvas, ground_point(image, u, v), &valid);
    EXPECT_EQ(valid, kValidObserved) << probe.du << "," << probe.dv;
    EXPECT_EQ(got, quadrant_colour(camera, u, v)) << probe.du << "," << probe.dv;
  }
  // Behind the camera nothing was observed.
  std::uint8_t valid = 1;
  bev_colour(ortho, canvas, kEgo - Eigen::Vector3d(3.0, 0.0, 0.0), &valid);
  EXPECT_EQ(valid, kValidNever);
}

TEST_P(OrthoRenderModes, NearerViewWinsOverMoreRecentAndEarlierCamera) {
  const PinholeCamera near_camera = make_camera(640, 480, 800.0, 30.0);
  const PinholeCamera far_camera = make_camera(640, 480, 800.0, 11.0);
  const CameraImage near_image = make_image(near_camera, ego_pose(), solid(near_camera, {0, 255, 0}), 3, 1);
  // The far view is more recent and comes first in camera order: it would win every tie-break.
  const CameraImage far_image = make_image(far_camera, ego_pose(kEgo - Eigen::Vector3d(6.0, 0.0, 0.0)),
                                           solid(far_camera, {255, 0, 0}), 0, 2);
  const BevCanvas canvas(kEgo.head<2>(), small_spec());
  for (const bool near_first : {true, false}) {
    OrthoImageRenderer renderer(flat_ground(), options(GetParam()), small_spec());
    renderer.add_image(near_first ? near_image : far_image);
    renderer.add_image(near_first ? far_image : near_image);
    const OrthoImage ortho = renderer.render(kEgo.head<2>());
    std::uint8_t valid = 0;
    EXPECT_EQ(bev_colour(ortho, canvas, kEgo + Eigen::Vector3d(2.0, 0.0, 0.0), &valid), cv::Vec3b(0, 255, 0));
    EXPECT_EQ(valid, kValidObserved);
    // Behind the near camera only the far one sees the ground.
    EXPECT_EQ(bev_colour(ortho, canvas, kEgo + Eigen::Vector3d(-2.5, 0.0, 0.0), &valid),
              cv::Vec3b(255, 0, 0));
    EXPECT_EQ(valid, kValidObserved);
  }
}

TEST_P(OrthoRenderModes, MaskedPixelsNeverReachTheBev) {
  const PinholeCamera camera = make_camera();
  cv::Mat rgb = solid(camera, {255, 0, 0});
  rgb.rowRange(80, 120).setTo(cv::Scalar(0, 0, 255));
  CameraImage image = make_image(camera, ego_pose(), rgb);
  image.mask = cv::Mat(camera.height(), camera.width(), CV_8U, cv::Scalar(0));
  image.mask.rowRange(80, 120).setTo(cv::Scalar(255));
  OrthoImageRenderer renderer(flat_ground(), options(GetParam()), small_spec());
  renderer.add_image(image);
  const OrthoImage ortho = renderer.render(kEgo.head<2>());
  std::vector<cv::Mat> channels;
  cv::split(ortho.rgb, channels);
  EXPECT_EQ(cv::countNonZero(channels[2]), 0);
  EXPECT_GT(ortho.observed, 1000u);
}

TEST_P(OrthoRenderModes, OutputIsByteIdenticalForOneAndTwoThreads) {
  auto render = [&](int threads) {
    oneapi::tbb::global_control limit(oneapi::tbb::global_control::max_allowed_parallelism, threads);
    OrthoOptions o = options(GetParam(), 4);
    o.ring_buffer_per_camera = 2;
    OrthoImageRenderer renderer(flat_ground(), o, small_spec());
    for (std::uint32_t seq = 1; seq <= 3; ++seq)
      for (int cam = 0; cam < 3; ++cam) {
        const PinholeCamera camera = make_camera(160, 120, 100.0 + 20 * cam, 25.0 + 5 * cam, 120.0 * cam);
        const SE3 pose = ego_pose(kEgo + Eigen::Vector3d(0.7 * seq, 0.2 * seq, 0.0), 5.0 * seq);
        renderer.add_image(make_image(camera, pose, quadrants(camera), cam, seq));
      }
    return renderer.render(kEgo.head<2>() + Eigen::Vector2d(1.0, 0.3));
  };
  const OrthoImage a = render(1), b = render(2);
  ASSERT_EQ(a.rgb.size(), b.rgb.size());
  EXPECT_EQ(cv::norm(a.rgb, b.rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(a.valid, b.valid, cv::NORM_INF), 0.0);
  EXPECT_EQ(a.filled, b.filled);
  EXPECT_GT(a.observed, 10000u);
}

INSTANTIATE_TEST_SUITE_P(BothModes, OrthoRenderModes,
                         ::testing::Values(OrthoMode::raycast, OrthoMode::inverse),
                         [](const auto& info) { return to_string(info.param); });

TEST(OrthoInverse, HeightTableFollowsATiltedMesh) {
  const double x0 = std::floor(kEgo.x()), y0 = std::floor(kEgo.y());
  auto height = [&](double x, double y) { return kEgo.z() + 0.05 * (x - x0) - 0.03 * (y - y0); };
  TriangleMesh mesh;
  add_plane(mesh, x0 - 8, y0 - 8, x0 + 8, y0 + 8, height);
  const EmbreeScene scene(mesh);
  const InverseProjector projector(mesh, scene, options(OrthoMode::inverse), nullptr);
  const BevCanvas canvas(kEgo.head<2>(), small_spec());
  const HeightTable table = projector.height_table(canvas);
  for (const auto& [c, r] : {std::pair{0, 0}, {250, 250}, {17, 400}, {500, 500}, {333, 1}}) {
    const Eigen::Vector2d xy = canvas.pixel_centre_to_city(c, r);
    EXPECT_NEAR(table.z.at<float>(r, c), height(xy.x(), xy.y()), 2e-5) << c << "," << r;
    EXPECT_GE(table.tri.at<std::int32_t>(r, c), 0);
  }
}

TEST(OrthoInverse, OccludedGroundIsNotPainted) {
  // A horizontal slab 1 m above the ground, 1.7..2.7 m ahead of a camera 1.5 m high: the ground
  // 5.1..8.1 m ahead is in its shadow (the ray from the camera crosses z = 1 m above the slab).
  TriangleMesh mesh = flat_ground();
  const double x0 = std::floor(kEgo.x()), y0 = std::floor(kEgo.y());
  add_plane(mesh, x0 + 2, y0 - 4, x0 + 3, y0 + 4, [](double, double) { return kEgo.z() + 1.0; });
  const PinholeCamera camera = make_camera(160, 120, 100.0, 30.0);
  BevCanvasSpec spec = small_spec();
  spec.half_extent_m = 8.0;
  OrthoImageRenderer renderer(mesh, options(OrthoMode::inverse), spec);
  renderer.add_image(make_image(camera, ego_pose(), solid(camera, {50, 60, 70})));
  const OrthoImage ortho = renderer.render(kEgo.head<2>());
  const BevCanvas canvas(kEgo.head<2>(), spec);
  std::uint8_t valid = 0;
  bev_colour(ortho, canvas, Eigen::Vector3d(kEgo.x() + 6.5, kEgo.y(), kEgo.z()), &valid);
  EXPECT_EQ(valid, kValidNever);
  EXPECT_EQ(bev_colour(ortho, canvas, Eigen::Vector3d(kEgo.x() + 1.2, kEgo.y(), kEgo.z()), &valid),
            cv::Vec3b(50, 60, 70));
  EXPECT_EQ(valid, kValidObserved);
}

}  // namespace
}  // namespace tbv
