#include "render/bev_canvas.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"

namespace tbv {
namespace {

// The first pose of the real sample log 7fab2350 (docs/log-format.md §2.8).
const Eigen::Vector2d kEgo(5172.668216028519, 2419.102799750701);

TEST(BevCanvas, SizeIs2001AtTwoCentimetres) {
  const BevCanvas canvas(kEgo);
  EXPECT_EQ(canvas.size_px(), 2001);
  EXPECT_EQ(canvas.half_extent_px(), 1000);
  EXPECT_EQ(canvas.cv_size(), cv::Size(2001, 2001));
  EXPECT_DOUBLE_EQ(canvas.resolution(), 0.02);
}

TEST(BevCanvas, CentreIsEgoSnappedToTheLattice) {
  const BevCanvas canvas(kEgo);
  // 5172.668216 / 0.02 = 258633.41 -> 258633; 2419.102800 / 0.02 = 120955.14 -> 120955.
  EXPECT_EQ(canvas.centre_index(), Eigen::Vector2d(258633.0, 120955.0));
  EXPECT_NEAR(canvas.centre().x(), 5172.66, 1e-9);
  EXPECT_NEAR(canvas.centre().y(), 2419.10, 1e-9);
}

TEST(BevCanvas, KnownCityPointsLandOnKnownPixels) {
  const BevCanvas canvas(kEgo);
  const Eigen::Vector2d centre = canvas.city_to_pixel({5172.66, 2419.10});
  EXPECT_NEAR(centre.x(), 1000.0, 1e-6);
  EXPECT_NEAR(centre.y(), 1000.0, 1e-6);
  // One metre east and one metre south: 50 px right and 50 px down (north-up).
  const Eigen::Vector2d p = canvas.city_to_pixel({5173.66, 2418.10});
  EXPECT_NEAR(p.x(), 1050.0, 1e-6);
  EXPECT_NEAR(p.y(), 1050.0, 1e-6);
  // The ego itself sits 0.41 px right of and 0.14 px above the centre pixel.
  const Eigen::Vector2d ego = canvas.city_to_pixel(kEgo);
  EXPECT_NEAR(ego.x(), 1000.41080, 1e-4);
  EXPECT_NEAR(ego.y(), 999.86001, 1e-4);
  // The corners of the window: 20 m from the centre in l-inf.
  EXPECT_NEAR(canvas.city_to_pixel({5152.66, 2439.10}).x(), 0.0, 1e-6);
  EXPECT_NEAR(canvas.city_to_pixel({5152.66, 2439.10}).y(), 0.0, 1e-6);
  EXPECT_NEAR(canvas.city_to_pixel({5192.66, 2399.10}).x(), 2000.0, 1e-6);
  EXPECT_NEAR(canvas.city_to_pixel({5192.66, 2399.10}).y(), 2000.0, 1e-6);
}

TEST(BevCanvas, PixelCityRoundTrips) {
  const BevCanvas canvas(kEgo);
  for (const Eigen::Vector2d& city :
       {Eigen::Vector2d(5160.123, 2430.987), Eigen::Vector2d(5190.0, 2400.5), kEgo}) {
    const Eigen::Vector2d back = canvas.pixel_to_city(canvas.city_to_pixel(city));
    EXPECT_NEAR(back.x(), city.x(), 1e-9);
    EXPECT_NEAR(back.y(), city.y(), 1e-9);
  }
  for (const Eigen::Vector2d& pixel :
       {Eigen::Vector2d(0, 0), Eigen::Vector2d(1234.25, 17.5), Eigen::Vector2d(2000, 2000)}) {
    const Eigen::Vector2d back = canvas.city_to_pixel(canvas.pixel_to_city(pixel));
    EXPECT_NEAR(back.x(), pixel.x(), 1e-7);
    EXPECT_NEAR(back.y(), pixel.y(), 1e-7);
  }
  const Eigen::Vector2d c = canvas.pixel_centre_to_city(1000, 1000);
  EXPECT_NEAR(c.x(), 5172.66, 1e-9);
  EXPECT_NEAR(c.y(), 2419.10, 1e-9);
  const Eigen::Vector2d corner = canvas.pixel_centre_to_city(0, 2000);
  EXPECT_NEAR(corner.x(), 5152.66, 1e-9);
  EXPECT_NEAR(corner.y(), 2399.10, 1e-9);
}

TEST(BevCanvas, FramesACentimetreApartShiftByWholePixels) {
  const BevCanvas a(kEgo);
  const BevCanvas b(kEgo + Eigen::Vector2d(0.01, 0.01));     // 258633.91 -> 258634; 120955.64 -> 120956
  const BevCanvas c(kEgo + Eigen::Vector2d(-0.003, 0.002));  // same lattice point as a
  const Eigen::Vector2d city(5171.2345678, 2421.9876543);
  const Eigen::Vector2d pa = a.city_to_pixel(city);
  const Eigen::Vector2d pb = b.city_to_pixel(city);
  const Eigen::Vector2d pc = c.city_to_pixel(city);
  EXPECT_EQ(pa.x() - pb.x(), 1.0);  // exact, not approximately
  EXPECT_EQ(pb.y() - pa.y(), 1.0);
  EXPECT_EQ(pa, pc);
  // Over many offsets the difference is always an exact integer.
  for (int i = 0; i < 200; ++i) {
    const Eigen::Vector2d shifted = kEgo + Eigen::Vector2d(0.0137 * i, -0.0291 * i);
    const Eigen::Vector2d d = a.city_to_pixel(city) - BevCanvas(shifted).city_to_pixel(city);
    EXPECT_EQ(d.x(), std::round(d.x())) << i;
    EXPECT_EQ(d.y(), std::round(d.y())) << i;
  }
}

TEST(BevCanvas, PixelCentresLieOnTheGlobalTwoCentimetreLattice) {
  for (const Eigen::Vector2d& ego :
       {kEgo, Eigen::Vector2d(123.4567, -98.7654), Eigen::Vector2d(0.011, 0.009)}) {
    const BevCanvas canvas(ego);
    for (const auto& [col, row] : {std::pair{0, 0}, std::pair{1000, 1000}, std::pair{1999, 7}}) {
      const Eigen::Vector2d city = canvas.pixel_centre_to_city(col, row) / 0.02;
      EXPECT_NEAR(city.x(), std::round(city.x()), 1e-6);
      EXPECT_NEAR(city.y(), std::round(city.y()), 1e-6);
    }
    // And the ego is within half a pixel of the centre pixel.
    const Eigen::Vector2d e = canvas.city_to_pixel(ego);
    EXPECT_LE(std::abs(e.x() - 1000.0), 0.5 + 1e-9);
    EXPECT_LE(std::abs(e.y() - 1000.0), 0.5 + 1e-9);
  }
}

TEST(BevCanvas, ContainsUsesHalfOpenPixelCells) {
  const BevCanvas canvas(kEgo);
  EXPECT_TRUE(canvas.contains_pixel({-0.5, -0.5}));
  EXPECT_TRUE(canvas.contains_pixel({2000.49, 0.0}));
  EXPECT_FALSE(canvas.contains_pixel({2000.5, 0.0}));
  EXPECT_FALSE(canvas.contains_pixel({0.0, -0.51}));
  EXPECT_TRUE(canvas.contains_city({5172.66 - 20.0, 2419.10}));
  EXPECT_TRUE(canvas.contains_city({5172.66 + 20.009, 2419.10}));
  EXPECT_FALSE(canvas.contains_city({5172.66 + 20.011, 2419.10}));
  EXPECT_EQ(BevCanvas::pixel_index({3.49, 3.5}), cv::Point(3, 4));
  EXPECT_EQ(BevCanvas::pixel_index({-0.5, 0.49}), cv::Point(0, 0));
}

TEST(BevCanvas, FixedPointHasShiftFractionalBits) {
  EXPECT_EQ(BevCanvas::to_fixed({1.5, 2.25}, 8), cv::Point(384, 576));
  EXPECT_EQ(BevCanvas::to_fixed({1.5, 2.25}, 0), cv::Point(2, 2));
  EXPECT_EQ(BevCanvas::to_fixed({-0.001953125, 1000.0}, 8), cv::Point(-1, 256000));
  const BevCanvas canvas(kEgo);
  EXPECT_EQ(canvas.city_to_fixed({5172.67, 2419.10}, 8), cv::Point(1000 * 256 + 128, 1000 * 256));
}

TEST(BevCanvas, ReferenceWindowIsOffsetByTheFractionalMetre) {
  BevCanvasSpec spec;
  spec.centre_rule = CentreRule::ReferenceTruncated;
  const BevCanvas reference(kEgo, spec);
  EXPECT_EQ(reference.centre_index(), Eigen::Vector2d(258600.0, 120950.0));  // trunc: 5172, 2419
  const BevCanvas aligned(kEgo);
  const Eigen::Vector2d city(5172.66, 2419.10);
  // Map content moves right and up by frac(e) (rounded to the lattice): 33 px and 5 px.
  EXPECT_NEAR(reference.city_to_pixel(city).x() - aligned.city_to_pixel(city).x(), 33.0, 1e-6);
  EXPECT_NEAR(reference.city_to_pixel(city).y() - aligned.city_to_pixel(city).y(), -5.0, 1e-6);
}

TEST(BevCanvas, RejectsInvalidSpecs) {
  BevCanvasSpec spec;
  spec.resolution_m_per_px = 0.0;
  EXPECT_THROW(BevCanvas(kEgo, spec), Error);
  spec = {};
  spec.half_extent_m = -1.0;
  EXPECT_THROW(BevCanvas(kEgo, spec), Error);
  EXPECT_THROW(BevCanvas(Eigen::Vector2d(std::nan(""), 0.0)), Error);
  spec = {};
  spec.resolution_m_per_px = 1e-5;
  EXPECT_THROW(BevCanvas(kEgo, spec), Error);
}

TEST(BevCanvas, SpecFromConfig) {
  const Config config = Config::from_yaml(
      "bev:\n  resolution_m_per_px: 0.05\n  half_extent_m: 10.0\nrasterize:\n  reference_window_offset: "
      "true\n",
      "test.yaml");
  const BevCanvasSpec spec = BevCanvasSpec::from_config(config);
  EXPECT_DOUBLE_EQ(spec.resolution_m_per_px, 0.05);
  EXPECT_DOUBLE_EQ(spec.half_extent_m, 10.0);
  EXPECT_EQ(spec.centre_rule, CentreRule::ReferenceTruncated);
  EXPECT_EQ(BevCanvas(kEgo, spec).size_px(), 401);
  const Config bad = Config::from_yaml("bev:\n  resolution_m_per_px: -1\n", "bad.yaml");
  EXPECT_THROW(BevCanvasSpec::from_config(bad), Error);
}

}  // namespace
}  // namespace tbv
