// The real AV2 sample log 7fab2350 (map, ground raster, calibration, LiDAR; it has no camera
// images): the map in its front-centre camera at the first sweep's pose, with the depth map of
// that sweep (the image time is taken equal to the sweep time, so no motion compensation).
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdlib>
#include <cstring>

#include "egoview/depth_map.h"
#include "egoview/egoview_renderer.h"
#include "formats/image_io.h"
#include "log/calibration.h"
#include "map/local_map.h"
#include "map/vector_map.h"
#include "perturb/frame_perturber.h"
#include "perturb/perturb_options.h"
#include "real_ego_scene.h"
#include "test_support.h"

namespace tbv {
namespace {

TEST(RealLogEgoView, OcclusionOnlyRemovesPixelsAndTheRoadIsDrawn) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::RealEgoScene s = testing::load_real_ego_scene(data);
  ASSERT_EQ(s.camera.width(), 1550);
  ASSERT_EQ(s.camera.height(), 2048);
  EXPECT_GT(s.depth.projected_points(), 10000);
  const LocalMap local = LocalMap::build(s.map, s.city_SE3_ego.translation().head<2>());
  ASSERT_FALSE(local.lanes.empty());
  const EgoViewRenderer renderer;
  EgoRenderStats stats;
  // Timing is only printed (best of 3, one thread), never asserted.
  cv::Mat occluded;
  double ms = 1e30;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    occluded = renderer.render(local, {s.camera, s.city_SE3_ego, &s.ground, &s.depth}, &stats);
    ms = std::min(
        ms, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
  }
  double depth_ms = 1e30;
  for (int i = 0; i < 3; ++i) {
    const auto start = std::chrono::steady_clock::now();
    const DepthMap again = DepthMap::from_sweep(s.points, SE3(), s.camera);
    depth_ms =
        std::min(depth_ms,
                 std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count());
    ASSERT_EQ(again.values().total(), s.depth.values().total());
    EXPECT_EQ(std::memcmp(again.values().data, s.depth.values().data, again.values().total() * sizeof(float)),
              0);
  }
  const cv::Mat open = renderer.render(local, {s.camera, s.city_SE3_ego, &s.ground, nullptr});
  spdlog::info("real 7fab2350 depth map: {:.1f} ms ({} points in the image, {} supported px)", depth_ms,
               s.depth.projected_points(), s.depth.supported_pixels());
  spdlog::info("real 7fab2350 ego map: {:.1f} ms, {} triangles, px: area {} lanes {} lines {} crosswalks {}",
               ms, stats.triangles, stats.drivable_area_px, stats.lane_polygon_px, stats.boundary_px,
               stats.crosswalk_px);
  EXPECT_GT(stats.lane_polygon_px, 100000);
  EXPECT_GT(stats.boundary_px, 1000);
  long drawn_occluded = 0, drawn_open = 0, extra = 0, unsupported = 0;
  for (int r = 0; r < open.rows; ++r) {
    for (int c = 0; c < open.cols; ++c) {
      const bool a = occluded.at<cv::Vec3b>(r, c) != cv::Vec3b(0, 0, 0);
      const bool b = open.at<cv::Vec3b>(r, c) != cv::Vec3b(0, 0, 0);
      drawn_occluded += a;
      drawn_open += b;
      extra += a && !b;
      unsupported += a && !std::isfinite(s.depth.at(c, r));
    }
  }
  // Watertight tessellation: no background pixel enclosed by drawn pixels on all four sides.
  long pinholes = 0;
  const cv::Vec3b black(0, 0, 0);
  for (int r = 1; r + 1 < open.rows; ++r)
    for (int c = 1; c + 1 < open.cols; ++c)
      pinholes += open.at<cv::Vec3b>(r, c) == black && open.at<cv::Vec3b>(r - 1, c) != black &&
                  open.at<cv::Vec3b>(r + 1, c) != black && open.at<cv::Vec3b>(r, c - 1) != black &&
                  open.at<cv::Vec3b>(r, c + 1) != black;
  EXPECT_EQ(pinholes, 0);
  EXPECT_EQ(extra, 0);        // the depth test never adds a pixel
  EXPECT_EQ(unsupported, 0);  // nothing is drawn where the LiDAR gives no depth
  EXPECT_GT(drawn_occluded, drawn_open / 2);
  // Row 0 looks far above the horizon: nothing of the ground map is there.
  for (int c = 0; c < open.cols; ++c) EXPECT_EQ(open.at<cv::Vec3b>(0, c), cv::Vec3b(0, 0, 0));
  if (const char* preview = std::getenv("TBV_EGOVIEW_PREVIEW")) {  // a folder for a side-by-side preview
    cv::Mat small, both;
    cv::hconcat(open, occluded, both);
    cv::resize(both, small, cv::Size(both.cols / 4, both.rows / 4), 0, 0, cv::INTER_AREA);
    image::write_png(std::filesystem::path(preview) / "egoview_7fab2350.png", small, 9);
  }
}

// A negative drawn from the positive (only the pixels its changed painter calls can touch are
// repainted) is byte-identical to drawing the negative's map from scratch, for every change
// the perturber makes on the real map; and the changes do change the image.
TEST(RealLogEgoView, VariantFromThePositiveEqualsAFullRender) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::RealEgoScene s = testing::load_real_ego_scene(data);
  const PerturbOptions options;
  const LocalMap local = LocalMap::build(s.map, s.city_SE3_ego.translation().head<2>(),
                                         perturb_local_map_options(20.0, options));
  const EgoViewRenderer renderer;
  const EgoViewScene scene{s.camera, s.city_SE3_ego, &s.ground, &s.depth};
  const EgoRendering base = renderer.render_base(local, scene);
  ASSERT_EQ(cv::norm(base.image, renderer.render(local, scene), cv::NORM_INF), 0.0);
  int compared = 0, changed = 0;
  for (std::int64_t ts : {315969975349927216LL, 315969975849927216LL, 315969976349927216LL}) {
    for (const Perturbation& p : perturb_frame(local, options, testing::kSampleLogId, ts, "variant-test")) {
      if (!p.ok) continue;
      const cv::Mat full = renderer.render(p.map, scene);
      const cv::Mat variant = renderer.render_variant(base, p.map, scene);
      ASSERT_EQ(full.size(), variant.size());
      EXPECT_EQ(cv::norm(full, variant, cv::NORM_INF), 0.0) << to_string(p.type) << " at " << ts;
      ++compared;
      changed += cv::norm(full, base.image, cv::NORM_INF) > 0.0 ? 1 : 0;
    }
  }
  EXPECT_GE(compared, 6);
  EXPECT_GE(changed, 3);
}

// EgoCanvas::paint_all (band of rows by band, as the renderer paints) gives the image and the
// per-entity pixel counts of paint() called entity by entity, with and without a scissor.
TEST(RealLogEgoView, PaintingInBandsEqualsPaintingEntityByEntity) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const testing::RealEgoScene s = testing::load_real_ego_scene(data);
  const LocalMap local = LocalMap::build(s.map, s.city_SE3_ego.translation().head<2>(),
                                         perturb_local_map_options(20.0, PerturbOptions{}));
  const EgoViewRenderer renderer;
  const EgoViewScene scene{s.camera, s.city_SE3_ego, &s.ground, &s.depth};
  const EgoRendering base = renderer.render_base(local, scene);
  ASSERT_GT(base.entities.size(), 10u);
  for (const cv::Rect scissor :
       {cv::Rect(0, 0, s.camera.width(), s.camera.height()), cv::Rect(301, 1017, 555, 470)}) {
    EgoCanvas one_by_one(s.camera, EgoViewOptions{}.near_plane_m, occlusion_test(scene, EgoViewOptions{}));
    EgoCanvas in_bands(s.camera, EgoViewOptions{}.near_plane_m, occlusion_test(scene, EgoViewOptions{}));
    one_by_one.set_scissor(scissor);
    in_bands.set_scissor(scissor);
    std::vector<const ProjectedEntity*> calls;
    std::vector<Rgb> colours;
    std::vector<long> expected;
    for (std::size_t i = 0; i < base.entities.size(); ++i) {
      calls.push_back(&base.projected[i]);
      colours.push_back(base.entities[i].colour);
      expected.push_back(one_by_one.paint(base.projected[i], base.entities[i].colour));
    }
    EXPECT_EQ(in_bands.paint_all(calls, colours), expected);
    EXPECT_EQ(cv::norm(one_by_one.image(), in_bands.image(), cv::NORM_INF), 0.0);
    EXPECT_GT(cv::countNonZero(in_bands.image().reshape(1)), 10000);
  }
}

}  // namespace
}  // namespace tbv
