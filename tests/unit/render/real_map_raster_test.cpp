// The map raster of the real sample log 7fab2350 (Pittsburgh) around its first pose.
#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <iostream>
#include <string>

#include "formats/image_io.h"
#include "formats/png_writer.h"
#include "map/local_map.h"
#include "render/map_rasterizer.h"
#include "test_support.h"

namespace tbv {
namespace {

// The first pose of the log (docs/log-format.md §2.8).
const Eigen::Vector2d kFirstPose(5172.668216028519, 2419.102799750701);

std::filesystem::path map_file(const std::filesystem::path& data) {
  const auto dir = data / "av2_sensor" / testing::kSampleLogId / "map";
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("log_map_archive_", 0) == 0 && entry.path().extension() == ".json") return entry.path();
  }
  return {};
}

int count_colour(const cv::Mat& image, Rgb c) {
  cv::Mat mask;
  cv::inRange(image, cv::Scalar(c.r, c.g, c.b), cv::Scalar(c.r, c.g, c.b), mask);
  return cv::countNonZero(mask);
}

struct RealRaster {
  cv::Mat image;
  RasterStats stats;
};

RealRaster render_real(const std::filesystem::path& data) {
  const VectorMap map = VectorMap::load_file(map_file(data));
  const BevCanvas canvas(kFirstPose);
  RealRaster out;
  out.image = MapRasterizer().render(LocalMap::build(map, kFirstPose), canvas, &out.stats);
  return out;
}

TEST(RealMapRaster, FirstPoseOf7fab2350HasRoadPaintAndCrosswalks) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  ASSERT_FALSE(map_file(data).empty());
  const RealRaster raster = render_real(data);
  const cv::Mat& image = raster.image;
  ASSERT_EQ(image.size(), cv::Size(2001, 2001));
  ASSERT_EQ(image.type(), CV_8UC3);
  const double pixels = 2001.0 * 2001.0;
  cv::Mat gray;
  cv::cvtColor(image, gray, cv::COLOR_RGB2GRAY);
  const double coverage = cv::countNonZero(gray) / pixels;
  EXPECT_GT(coverage, 0.25) << "a Pittsburgh street scene is mostly road";
  EXPECT_LT(coverage, 1.0);
  EXPECT_GT(count_colour(image, bev_colour::kDrivableArea) / pixels, 0.01);
  EXPECT_GT(count_colour(image, bev_colour::kLanePolygon) / pixels, 0.05);
  EXPECT_GT(count_colour(image, bev_colour::kWhite), 1000);
  EXPECT_GT(count_colour(image, bev_colour::kYellow), 1000);
  EXPECT_GT(count_colour(image, bev_colour::kRed), 1000);
  EXPECT_GT(raster.stats.lane_polygons, 5);
  EXPECT_GT(raster.stats.drivable_areas, 0);
  EXPECT_EQ(raster.stats.crosswalks_unfit, 0);
  // The ego drives on a lane: the centre pixel is lane gray or paint, never background.
  EXPECT_NE(image.at<cv::Vec3b>(1000, 1000), cv::Vec3b(0, 0, 0));
}

// The PNG of the raster decodes to exactly the raster in memory, whatever layout the encoder
// picks (palette when the blends stay within 256 colours, else RGB). And a row-redrawn copy
// (as tbv-perturb makes its negatives) of the unchanged map over a black image is the raster.
TEST(RealMapRaster, PngIsLosslessAndRowRedrawEqualsTheFullRender) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const cv::Mat image = render_real(data).image;
  const std::string png = image::encode_png(image);
  EXPECT_EQ(cv::norm(image::decode_png(png, "map"), image, cv::NORM_INF), 0.0);
  std::cout << "real map raster: " << png::distinct_colours(image) << " colours, PNG colour type "
            << int(static_cast<unsigned char>(png.at(25))) << ", " << png.size() << " bytes\n";

  const VectorMap map = VectorMap::load_file(map_file(data));
  const LocalMap local = LocalMap::build(map, kFirstPose);
  const BevCanvas canvas(kFirstPose);
  cv::Mat half = image.clone();
  half.rowRange(700, 1300).setTo(cv::Scalar::all(0));
  const cv::Mat redrawn = MapRasterizer().render_rows(local, canvas, half, cv::Range(700, 1300));
  EXPECT_EQ(cv::norm(redrawn, image, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv::norm(MapRasterizer().render_rows(local, canvas, image, cv::Range(0, 0)), image, cv::NORM_INF),
            0.0);
}

}  // namespace
}  // namespace tbv
