// The camera texture cache: texels are the analytic texture at their centres, results never
// depend on eviction, budget or threads, and cached camera images match the analytic ones.
#include "sim/texture_cache.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>
#include <tbb/parallel_for.h>

#include <cmath>
#include <optional>
#include <vector>

#include "sim/camera_simulator.h"
#include "sim/ground_surface.h"
#include "sim/procedural_town.h"
#include "sim/sensor_rig.h"
#include "sim/sim_scene.h"
#include "sim/world_texture.h"

namespace tbv::sim {
namespace {

class TextureCacheTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    town_ = new Town(build_procedural_town(TownParams{}, 3));
    TextureParams tp;
    tp.seed = 5;
    std::vector<Polyline2> rings;
    for (const auto& d : town_->map.drivable_areas) rings.push_back(to_xy(d.boundary));
    texture_ = new WorldTexture(tp, rings, paint_from_map(town_->map, tp));
  }
  static void TearDownTestSuite() {
    delete texture_;
    delete town_;
  }
  /// Sample points around the east arm's lane lines, crosswalk and kerb, with footprints
  /// spanning every level.
  static std::vector<Eigen::Vector3d> probes() {
    std::vector<Eigen::Vector3d> out;
    for (int k = 0; k < 3000; ++k) {
      const double x = 1203.0 + 0.0371 * k, y = 2191.0 + std::fmod(0.713 * k, 18.0);
      out.emplace_back(x, y, 0.004 * std::pow(1.0021, k));  // 4 mm ... 2 m
    }
    return out;
  }
  static Town* town_;
  static WorldTexture* texture_;
};
Town* TextureCacheTest::town_ = nullptr;
WorldTexture* TextureCacheTest::texture_ = nullptr;

TEST_F(TextureCacheTest, TexelsAreTheAnalyticTextureAtTheirCentres) {
  const TextureCache cache(*texture_);
  TextureCache::Cursor cursor;
  ASSERT_EQ(cache.levels(), 8);
  EXPECT_DOUBLE_EQ(cache.texel_m(0), 0.01);
  EXPECT_DOUBLE_EQ(cache.texel_m(7), 1.28);
  for (int level : {0, 2, 5, 7})
    for (int k = 0; k < 40; ++k) {
      const double s = cache.texel_m(level);
      // Points on paint (y = 2196.5 dashed line, y = 2200.15 yellow) and on asphalt.
      const auto i = static_cast<std::int64_t>(std::floor((1212.0 + 0.93 * k) / s));
      const auto j = static_cast<std::int64_t>(std::floor((2196.4 + 0.09 * k) / s));
      const Rgb expect = texture_->color_at((i + 0.5) * s, (j + 0.5) * s, s);
      const Rgb got = cache.texel(level, i, j, cursor);
      EXPECT_LT((got - expect).cwiseAbs().maxCoeff(), 1.0f / 128 + 1e-4f) << level << " " << i << " " << j;
      // Bilinear sampling reproduces a texel at its centre.
      EXPECT_EQ(cache.sample_level(level, (i + 0.5) * s, (j + 0.5) * s, cursor), got);
    }
}

TEST_F(TextureCacheTest, BilinearCrossesTileEdgesThroughTheApron) {
  const TextureCache cache(*texture_);
  TextureCache::Cursor cursor;
  const double s = cache.texel_m(0);
  // Texels 63 and 64 of a row belong to neighbouring tiles; between their centres the sample
  // uses tile k's apron column and must equal the interpolation of the two stored texels.
  const std::int64_t i = 64 * 1900 + 63, j = 64 * 3434 + 63;  // x ~ 1216.6, y ~ 2197.8
  const Rgb a = cache.texel(0, i, j, cursor), b = cache.texel(0, i + 1, j, cursor);
  const Rgb c = cache.texel(0, i, j + 1, cursor), d = cache.texel(0, i + 1, j + 1, cursor);
  const Rgb got = cache.sample_level(0, (i + 0.75) * s, (j + 0.75) * s, cursor);
  const Rgb expect = (a * 0.75f + b * 0.25f) * 0.75f + (c * 0.75f + d * 0.25f) * 0.25f;
  EXPECT_LT((got - expect).cwiseAbs().maxCoeff(), 1e-3f);
}

TEST_F(TextureCacheTest, NearestLevelSamplingUsesTheLevelClosestInLog2) {
  const TextureCache cache(*texture_);
  TextureCache::Cursor cursor;
  const double x = 1214.37, y = 2196.52;  // on the dashed lane line
  // With the -0.5 bias a footprint f maps to f / 1 cm / sqrt(2) level-0 texels, so level L
  // is used from 2^(L - 1/2) to 2^(L + 1/2) of those: from 2^L cm to 2^(L + 1) cm footprints.
  for (int level = 0; level < cache.levels(); ++level) {
    const double lo = 0.01 * std::exp2(level), hi = 2 * lo;
    for (double f : {lo * 1.001, std::sqrt(lo * hi), hi * 0.999})
      EXPECT_EQ(cache.sample_nearest_level(x, y, f, cursor), cache.sample_level(level, x, y, cursor))
          << level << " " << f;
  }
  EXPECT_EQ(cache.sample_nearest_level(x, y, 0.002, cursor), cache.sample_level(0, x, y, cursor));
  EXPECT_EQ(cache.sample_nearest_level(x, y, 50.0, cursor), cache.sample_level(7, x, y, cursor));
}

TEST_F(TextureCacheTest, ResultsDoNotDependOnEvictionBudgetOrThreads) {
  const auto pts = probes();
  const TextureCache reference(*texture_);
  std::vector<Rgb> expect(pts.size());
  {
    TextureCache::Cursor cursor;
    for (std::size_t k = 0; k < pts.size(); ++k)
      expect[k] = reference.sample(pts[k].x(), pts[k].y(), pts[k].z(), cursor);
  }
  // A cache with room for one tile computes nearly every tile privately.
  TextureCacheOptions tiny;
  tiny.max_bytes = 1;
  const TextureCache scratch_only(*texture_, tiny);
  // A cache evicted every 100 samples.
  TextureCache evicting(*texture_);
  // Two threads filling one cache concurrently.
  const TextureCache shared(*texture_);
  std::vector<Rgb> concurrent(pts.size());
  tbb::parallel_for(std::size_t{0}, pts.size(), std::size_t{7}, [&](std::size_t k) {
    TextureCache::Cursor cursor;
    for (std::size_t m = k; m < std::min(k + 7, pts.size()); ++m)
      concurrent[m] = shared.sample(pts[m].x(), pts[m].y(), pts[m].z(), cursor);
  });
  TextureCache::Cursor c1;
  std::optional<TextureCache::Cursor> c2;  // a cursor must not outlive an eviction
  for (std::size_t k = 0; k < pts.size(); ++k) {
    if (k % 100 == 0) {
      evicting.set_epoch(static_cast<std::uint32_t>(k / 100 + 1));
      evicting.evict_unused_before(static_cast<std::uint32_t>(k / 100 + 1));
      c2.emplace();
    }
    ASSERT_EQ(scratch_only.sample(pts[k].x(), pts[k].y(), pts[k].z(), c1), expect[k]) << k;
    ASSERT_EQ(evicting.sample(pts[k].x(), pts[k].y(), pts[k].z(), *c2), expect[k]) << k;
    ASSERT_EQ(concurrent[k], expect[k]) << k;
  }
  EXPECT_LE(scratch_only.tile_count(), 1u);  // the budget never goes below one tile
  EXPECT_GT(scratch_only.tiles_filled(), reference.tiles_filled());
  EXPECT_GT(reference.tile_count(), 10u);
  EXPECT_EQ(reference.bytes(), reference.tile_count() * reference.tile_bytes());
}

TEST_F(TextureCacheTest, PrefilteredSamplesStayCloseToTheAnalyticFilter) {
  const TextureCache cache(*texture_);
  TextureCache::Cursor cursor;
  double sum = 0;
  int n = 0;
  for (const auto& p : probes()) {
    const Rgb a = texture_->color_at(p.x(), p.y(), p.z());
    const Rgb c = cache.sample(p.x(), p.y(), p.z(), cursor);
    sum += (a - c).cwiseAbs().mean();
    ++n;
  }
  // Most probes are on asphalt, some on paint edges where the two filters differ most.
  EXPECT_LT(sum / n, 4.0);
}

TEST_F(TextureCacheTest, CachedCameraImageMatchesTheAnalyticImage) {
  const AnalyticGround ground(town_->ground);
  const HeightGrid grid = sample_analytic(ground, 1000, 2000, 1140, 2140, 1300, 2260);
  const SimScene scene(grid, town_->boxes);
  const SensorRig rig = procedural_rig();
  const SimCamera& cam = *rig.find_camera("ring_side_left");
  const SE3 pose(Eigen::Matrix3d::Identity(),
                 Eigen::Vector3d(1225, 2198.25, ground.height(1225, 2198.25) + 0.33));
  CameraRenderOptions o;
  o.noise_sigma = 0;
  const TextureCache cache(*texture_);
  const cv::Mat analytic = render_camera(scene, *texture_, cam, pose, o, 3);
  const cv::Mat cached = render_camera(scene, cache, cam, pose, o, 3);
  cv::Mat diff;
  cv::absdiff(analytic, cached, diff);
  const cv::Scalar mean = cv::mean(diff);
  EXPECT_LT((mean[0] + mean[1] + mean[2]) / 3, 2.0);
  // Large differences only on a thin set of edge pixels.
  cv::Mat big;
  cv::cvtColor(diff, big, cv::COLOR_RGB2GRAY);
  EXPECT_LT(cv::countNonZero(cv::Mat(big > 25)), analytic.rows * analytic.cols / 200);
  EXPECT_GT(cache.tile_count(), 10u);
}

}  // namespace
}  // namespace tbv::sim
