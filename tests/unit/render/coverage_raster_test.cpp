#include "render/coverage_raster.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>

namespace tbv {
namespace {

double total_coverage(const CoverageRaster& raster) {
  double sum = 0.0;
  for (int r = 0; r < raster.height(); ++r)
    for (int c = 0; c < raster.width(); ++c) sum += raster.coverage(c, r);
  return sum;
}

TEST(CoverageRaster, CoverageIsTheExactAreaInsideEachPixel) {
  CoverageRaster raster(10, 10);
  // Pixel (c, r) covers [c - 0.5, c + 0.5) x [r - 0.5, r + 0.5): this square covers pixel (2, 3)
  // fully, a quarter of pixel (4, 3) and half of (2, 4) and (3, 4).
  raster.add_ring({{1.5, 2.5}, {4.0, 2.5}, {4.0, 4.0}, {1.5, 4.0}});
  raster.commit_max();
  EXPECT_FLOAT_EQ(raster.coverage(2, 3), 1.0f);
  EXPECT_FLOAT_EQ(raster.coverage(4, 3), 0.5f);
  EXPECT_FLOAT_EQ(raster.coverage(2, 4), 0.5f);
  EXPECT_FLOAT_EQ(raster.coverage(4, 4), 0.25f);
  EXPECT_FLOAT_EQ(raster.coverage(5, 3), 0.0f);
  EXPECT_NEAR(total_coverage(raster), 2.5 * 1.5, 1e-5);
}

TEST(CoverageRaster, SlantedTriangleAreaIsConserved) {
  CoverageRaster raster(20, 20);
  raster.add_ring({{1.3, 2.7}, {17.9, 5.1}, {6.2, 15.8}});  // either orientation works
  raster.commit_max();
  const double area = 0.5 * std::abs((17.9 - 1.3) * (15.8 - 2.7) - (6.2 - 1.3) * (5.1 - 2.7));
  EXPECT_NEAR(total_coverage(raster), area, 1e-3);
}

TEST(CoverageRaster, AbuttingRingsJoinWithoutASeamAndBlendOnce) {
  CoverageRaster raster(8, 8);
  // Two rectangles sharing the edge x = 3.0 (through the middle of column 3).
  raster.add_ring({{0.5, 0.5}, {3.0, 0.5}, {3.0, 5.5}, {0.5, 5.5}});
  raster.add_ring({{5.5, 0.5}, {3.0, 0.5}, {3.0, 5.5}, {5.5, 5.5}});  // opposite orientation
  cv::Mat image(8, 8, CV_8UC3, cv::Scalar::all(0));
  raster.composite(image, Rgb{200, 100, 50});
  EXPECT_EQ(image.at<cv::Vec3b>(3, 3), cv::Vec3b(200, 100, 50));
  EXPECT_TRUE(raster.clean());
  // A half-covered pixel blends halfway.
  CoverageRaster half(8, 8);
  half.add_ring({{0.5, 0.5}, {3.0, 0.5}, {3.0, 5.5}, {0.5, 5.5}});
  cv::Mat gray(8, 8, CV_8UC1, cv::Scalar(100));
  half.composite(gray, Rgb{200, 0, 0});
  EXPECT_EQ(gray.at<uchar>(2, 3), 150);
  EXPECT_EQ(gray.at<uchar>(2, 1), 200);
  EXPECT_EQ(gray.at<uchar>(2, 4), 100);
}

TEST(CoverageRaster, ARowWindowDrawsExactlyThoseRows) {
  const Polyline2 ring = {{1.3, 0.7}, {17.9, 5.1}, {6.2, 18.8}, {2.0, 9.25}};
  CoverageRaster full(20, 20);
  full.add_ring(ring);
  cv::Mat everything(20, 20, CV_8UC3, cv::Scalar(10, 20, 30));
  full.composite(everything, Rgb{200, 100, 50});
  CoverageRaster band(20, 20);
  band.set_row_window(6, 11);
  EXPECT_EQ(band.first_row(), 6);
  EXPECT_EQ(band.last_row(), 11);
  band.add_ring(ring);
  cv::Mat some(20, 20, CV_8UC3, cv::Scalar(10, 20, 30));
  band.composite(some, Rgb{200, 100, 50});
  EXPECT_TRUE(band.clean());
  for (int r = 0; r < 20; ++r) {
    const cv::Mat expected =
        r >= 6 && r <= 11 ? everything.row(r) : cv::Mat(1, 20, CV_8UC3, cv::Scalar(10, 20, 30));
    EXPECT_EQ(cv::norm(some.row(r), expected, cv::NORM_INF), 0.0) << "row " << r;
  }
}

TEST(CoverageRaster, GeometryBeyondTheImageIsFoldedNotLost) {
  CoverageRaster raster(6, 6);
  raster.add_ring({{-40.0, -40.0}, {2.0, -40.0}, {2.0, 40.0}, {-40.0, 40.0}});
  raster.commit_max();
  EXPECT_FLOAT_EQ(raster.coverage(0, 0), 1.0f);
  EXPECT_FLOAT_EQ(raster.coverage(1, 5), 1.0f);
  EXPECT_FLOAT_EQ(raster.coverage(2, 3), 0.5f);
  EXPECT_FLOAT_EQ(raster.coverage(3, 3), 0.0f);
}

}  // namespace
}  // namespace tbv
