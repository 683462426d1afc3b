// Hole filling, the valid-mask values, quantities of the view-quality key and the TbV ego masks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "ortho/ego_mask.h"
#include "ortho/hole_fill.h"
#include "ortho/ortho_renderer.h"
#include "test_support.h"

namespace tbv {
namespace {

TEST(OrthoHoleFill, FillsAOnePixelGapInsideAndLeavesOutsideUnobserved) {
  cv::Mat rgb(41, 41, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat valid(41, 41, CV_8U, cv::Scalar(kValidNever));
  const cv::Rect square(10, 10, 21, 21);
  rgb(square).setTo(cv::Scalar(100, 150, 200));
  valid(square).setTo(cv::Scalar(kValidObserved));
  rgb.col(20).setTo(cv::Scalar(0, 0, 0));  // a 1-px gap through the whole square
  valid.col(20).rowRange(10, 31).setTo(cv::Scalar(kValidNever));
  const std::size_t filled = fill_holes(rgb, valid, 2);
  EXPECT_EQ(filled, 21u);
  for (int r = 10; r <= 30; ++r) {
    EXPECT_EQ(valid.at<std::uint8_t>(r, 20), kValidFilled) << r;
    EXPECT_EQ(rgb.at<cv::Vec3b>(r, 20), cv::Vec3b(100, 150, 200)) << r;
  }
  EXPECT_EQ(valid.at<std::uint8_t>(15, 15), kValidObserved);
  for (const cv::Point p :
       {cv::Point(5, 5), cv::Point(9, 20), cv::Point(31, 20), cv::Point(20, 9), cv::Point(20, 31)}) {
    EXPECT_EQ(valid.at<std::uint8_t>(p), kValidNever) << p;
    EXPECT_EQ(rgb.at<cv::Vec3b>(p), cv::Vec3b(0, 0, 0)) << p;
  }
}

// The canvas edge is a crop, not the edge of what was observed: a gap that reaches it is filled
// up to the edge (the sparse far rows at the crop's corners), and the closing does not erode
// k pixels in from the edge.
TEST(OrthoHoleFill, GapsReachingTheCanvasEdgeAreFilledToTheEdge) {
  cv::Mat rgb(30, 30, CV_8UC3, cv::Scalar(80, 90, 100));
  cv::Mat valid(30, 30, CV_8U, cv::Scalar(kValidObserved));
  rgb.col(15).setTo(cv::Scalar(0, 0, 0));
  valid.col(15).setTo(cv::Scalar(kValidNever));  // a 1-px gap from the top edge to the bottom edge
  EXPECT_EQ(fill_holes(rgb, valid, 2), 30u);
  for (int r = 0; r < 30; ++r) {
    EXPECT_EQ(valid.at<std::uint8_t>(r, 15), kValidFilled) << r;
    EXPECT_EQ(rgb.at<cv::Vec3b>(r, 15), cv::Vec3b(80, 90, 100)) << r;
  }
}

TEST(OrthoHoleFill, BlendsTheRimAndRespectsTheLimit) {
  cv::Mat rgb(30, 60, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat valid(30, 60, CV_8U, cv::Scalar(kValidNever));
  rgb(cv::Rect(0, 0, 20, 30)).setTo(cv::Scalar(0, 0, 0));
  rgb(cv::Rect(23, 0, 9, 30)).setTo(cv::Scalar(200, 200, 200));
  valid(cv::Rect(0, 0, 20, 30)).setTo(cv::Scalar(kValidObserved));  // black, observed
  valid(cv::Rect(23, 0, 9, 30)).setTo(cv::Scalar(kValidObserved));  // grey; a 3-px gap 20..22
  rgb(cv::Rect(50, 0, 10, 30)).setTo(cv::Scalar(50, 50, 50));
  valid(cv::Rect(50, 0, 10, 30)).setTo(cv::Scalar(kValidObserved));  // 18 px away: too far for k = 4
  fill_holes(rgb, valid, 4);
  EXPECT_EQ(valid.at<std::uint8_t>(15, 20), kValidFilled);
  EXPECT_EQ(valid.at<std::uint8_t>(15, 22), kValidFilled);
  // Pass 1 copies each rim inward, pass 2 meets in the middle: the mean of the two sides.
  EXPECT_EQ(rgb.at<cv::Vec3b>(15, 20)[0], 0);
  EXPECT_EQ(rgb.at<cv::Vec3b>(15, 21)[0], 100);
  EXPECT_EQ(rgb.at<cv::Vec3b>(15, 22)[0], 200);
  for (int c = 32; c < 50; ++c) EXPECT_EQ(valid.at<std::uint8_t>(15, c), kValidNever) << c;
}

/// An affine colour (x, y in pixels): exact integers everywhere, within 0..255 on 80 x 80.
cv::Vec3b affine_colour(int x, int y) {
  return cv::Vec3b(static_cast<std::uint8_t>(10 + x + y), static_cast<std::uint8_t>(200 - x - y),
                   static_cast<std::uint8_t>(50 + 2 * x));
}

bool in_triangle(cv::Point p, cv::Point a, cv::Point b, cv::Point c) {
  const auto edge = [](cv::Point u, cv::Point v, cv::Point q) {
    return static_cast<long>(v.x - u.x) * (q.y - u.y) - static_cast<long>(v.y - u.y) * (q.x - u.x);
  };
  const long d1 = edge(a, b, p), d2 = edge(b, c, p), d3 = edge(c, a, p);
  return (d1 >= 0 && d2 >= 0 && d3 >= 0) || (d1 <= 0 && d2 <= 0 && d3 <= 0);
}

// Linear interpolation over a triangulation reproduces an affine function exactly inside the
// convex hull of the samples and invents nothing outside it.
TEST(OrthoLinearFill, ReproducesAnAffineFunctionInsideTheHullOnly) {
  const cv::Point a(5, 5), b(72, 12), c(20, 74);  // the hull: these are samples
  cv::Mat rgb(80, 80, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat valid(80, 80, CV_8U, cv::Scalar(kValidNever));
  int samples = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      const cv::Point p(x, y);
      const bool corner = p == a || p == b || p == c;
      // A sparse irregular pattern plus a solid block (its inside is not triangulated).
      const bool sampled = (x * 7 + y * 13) % 11 == 0 || (x >= 25 && x < 40 && y >= 20 && y < 35);
      if (!corner && !(sampled && in_triangle(p, a, b, c))) continue;
      rgb.at<cv::Vec3b>(p) = affine_colour(x, y);
      valid.at<std::uint8_t>(p) = kValidObserved;
      ++samples;
    }
  const std::size_t filled = fill_linear_triangulation(rgb, valid);
  EXPECT_GT(filled, 1000u);
  std::size_t inside = 0;
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x) {
      const cv::Point p(x, y);
      if (in_triangle(p, a, b, c)) {
        ++inside;
        EXPECT_NE(valid.at<std::uint8_t>(p), kValidNever) << p;
        EXPECT_EQ(rgb.at<cv::Vec3b>(p), affine_colour(x, y)) << p;
      } else {
        EXPECT_EQ(valid.at<std::uint8_t>(p), kValidNever) << p;
        EXPECT_EQ(rgb.at<cv::Vec3b>(p), cv::Vec3b(0, 0, 0)) << p;
      }
    }
  EXPECT_EQ(inside, filled + static_cast<std::size_t>(samples));
  // Deterministic: a second run gives the same image.
  cv::Mat rgb2(80, 80, CV_8UC3, cv::Scalar(0, 0, 0)), valid2(80, 80, CV_8U, cv::Scalar(kValidNever));
  for (int y = 0; y < 80; ++y)
    for (int x = 0; x < 80; ++x)
      if (valid.at<std::uint8_t>(y, x) == kValidObserved) {
        rgb2.at<cv::Vec3b>(y, x) = rgb.at<cv::Vec3b>(y, x);
        valid2.at<std::uint8_t>(y, x) = kValidObserved;
      }
  fill_linear_triangulation(rgb2, valid2);
  EXPECT_EQ(cv::norm(rgb, rgb2, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(valid, valid2, cv::NORM_INF), 0.0);
}

TEST(OrthoLinearFill, FewerThanThreeSamplesOrACollinearSetFillNothing) {
  cv::Mat rgb(20, 20, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::Mat valid(20, 20, CV_8U, cv::Scalar(kValidNever));
  valid.at<std::uint8_t>(3, 3) = valid.at<std::uint8_t>(10, 12) = kValidObserved;
  EXPECT_EQ(fill_linear_triangulation(rgb, valid), 0u);
  valid.row(5).setTo(cv::Scalar(kValidObserved));
  valid.at<std::uint8_t>(3, 3) = valid.at<std::uint8_t>(10, 12) = kValidNever;
  EXPECT_EQ(fill_linear_triangulation(rgb, valid), 0u);
}

// ortho.max_range_m: crop (default: the crop's corner distance + margin), none, or metres.
TEST(OrthoOptions, RangeRuleCropNoneOrMetres) {
  const auto options = [](const std::string& yaml) {
    return OrthoOptions::from_config(Config::from_yaml(yaml, "t.yaml"));
  };
  EXPECT_DOUBLE_EQ(options("bev: {half_extent_m: 20}").max_range_m,
                   std::sqrt(2.0) * 20.0 + kCropRangeMarginM);
  EXPECT_DOUBLE_EQ(options("bev: {half_extent_m: 30}\northo: {max_range_m: crop}").max_range_m,
                   std::sqrt(2.0) * 30.0 + kCropRangeMarginM);
  EXPECT_TRUE(std::isinf(options("ortho: {max_range_m: none}").max_range_m));
  EXPECT_DOUBLE_EQ(options("ortho: {max_range_m: 25}").max_range_m, 25.0);
  EXPECT_THROW(options("ortho: {max_range_m: far}"), Error);
  EXPECT_THROW(options("ortho: {max_range_m: -1}"), Error);
  EXPECT_EQ(options("ortho: {fill: linear_triangulation}").fill, GapFill::linear_triangulation);
  EXPECT_EQ(options("{}").fill, GapFill::closing);
  EXPECT_THROW(options("ortho: {fill: nearest}"), Error);
  // Every point of the crop is within the default range of a camera 2 m from the ego origin
  // and 2 m above the ground.
  const double corner = std::hypot(std::sqrt(2.0) * 20.0 + 2.0, 2.0);
  EXPECT_LT(corner, options("{}").max_range_m);
}

TEST(OrthoQuality, KeyOrdersFootprintThenRecencyThenCameraOrder) {
  EXPECT_LT(observation_key(100, 1, 6), observation_key(101, 9, 0));  // smaller footprint first
  EXPECT_LT(observation_key(100, 9, 6), observation_key(100, 8, 0));  // then the more recent cast
  EXPECT_LT(observation_key(100, 9, 2), observation_key(100, 9, 3));  // then the camera order
  EXPECT_LT(pixel_footprint_m(5.0, 1.0, 1000.0), pixel_footprint_m(10.0, 1.0, 1000.0));
  EXPECT_LT(pixel_footprint_m(5.0, 1.0, 1000.0), pixel_footprint_m(5.0, 0.2, 1000.0));
  EXPECT_EQ(quantise_footprint(0.00123), 123);
  EXPECT_EQ(quantise_footprint(10.0), 65535);
}

// quantise_footprint rounds by truncation; it must equal the std::round definition everywhere,
// halves and their neighbours included, or the observation keys (and the orthoimages) change.
std::uint16_t quantise_with_std_round(double footprint_m) {
  const double q = std::round(footprint_m / 1e-5);
  if (!(q >= 0.0)) return 65535;
  return static_cast<std::uint16_t>(std::min(q, 65535.0));
}

TEST(OrthoFootprint, QuantisingMatchesStdRound) {
  std::vector<double> values = {0.0,      -0.0,  1e-7,         -1e-7,
                                -4.9e-6,  -5e-6, -5.1e-6,      0.655345,
                                0.655355, 10.0,  std::nan(""), std::numeric_limits<double>::infinity(),
                                -1.0};
  for (int k = 0; k < 70000; k += 7) {
    const double half = (k + 0.5) * 1e-5;  // near ties, on both sides
    values.insert(values.end(), {half, std::nextafter(half, 0.0), std::nextafter(half, 1.0), k * 1e-5});
  }
  for (double d = 1e-6; d < 1.0; d *= 1.0003) values.push_back(d);
  for (const double v : values) EXPECT_EQ(quantise_footprint(v), quantise_with_std_round(v)) << v;
}

TEST(OrthoQuality, DecodeScaleKeepsFullResolutionAtTbvSizes) {
  const SE3 mount;
  const PinholeCamera front("ring_front_center", 1550, 2048, 1686.2, 1686.2, 771.3, 1030.5, mount);
  const PinholeCamera ring("ring_side_left", 1024, 775, 842.0, 842.0, 511.0, 387.0, mount);
  OrthoOptions o;
  o.max_range_m = 25.0;
  EXPECT_EQ(decode_scale_for(front, o, 0.02), 1);
  EXPECT_EQ(decode_scale_for(ring, o, 0.02), 1);
  EXPECT_EQ(decode_scale_for(front, o, 0.10), 4);  // 4 * 25 / 1686 = 5.9 cm <= 10 cm
  o.decode_scale = 2;
  EXPECT_EQ(decode_scale_for(ring, o, 0.02), 2);
}

TEST(OrthoEgoMask, TbvDefaultsApplyAtTheirImageSizes) {
  const auto dir = testing::source_dir() / "configs" / "masks";
  const auto masks =
      load_ego_masks(dir, {"ring_rear_left", "ring_front_center", "ring_rear_right", "ring_side_left"});
  ASSERT_EQ(masks.size(), 3u);
  // Front centre: full resolution, portrait.
  const cv::Mat front = masks.at("ring_front_center").rasterize(cv::Size(1550, 2048));
  EXPECT_EQ(front.at<std::uint8_t>(2040, 775), 255);
  EXPECT_EQ(front.at<std::uint8_t>(1700, 775), 0);
  EXPECT_EQ(front.at<std::uint8_t>(1900, 5), 255);  // below (0,1887)
  EXPECT_EQ(front.at<std::uint8_t>(1870, 5), 0);
  // Rear left: drawn at 2048x1550, used at 1024x775 (x0.5): (0,1359)->(0,679.5), (1539,1549)->(769.5,774.5).
  const cv::Mat rear_left = masks.at("ring_rear_left").rasterize(cv::Size(1024, 775));
  EXPECT_EQ(rear_left.at<std::uint8_t>(770, 100), 255);
  EXPECT_EQ(rear_left.at<std::uint8_t>(690, 10), 255);
  EXPECT_EQ(rear_left.at<std::uint8_t>(660, 10), 0);
  EXPECT_EQ(rear_left.at<std::uint8_t>(770, 1000), 0);  // right of (769.5, 774.5)
  const cv::Mat rear_right = masks.at("ring_rear_right").rasterize(cv::Size(1024, 775));
  EXPECT_EQ(rear_right.at<std::uint8_t>(770, 1000), 255);
  EXPECT_EQ(rear_right.at<std::uint8_t>(600, 1000), 0);
  EXPECT_THROW(masks.at("ring_rear_left").rasterize(cv::Size(1024, 1024)), Error);
}

}  // namespace
}  // namespace tbv
