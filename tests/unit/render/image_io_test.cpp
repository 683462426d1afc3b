#include "formats/image_io.h"

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "core/error.h"
#include "core/files.h"
#include "formats/png_writer.h"
#include "test_support.h"

namespace tbv {
namespace {

const char* kFrontJpeg = "ring_front_center_315969975349927216.jpg";  // 1550 x 2048 (W x H)
const char* kRearJpeg = "ring_rear_left_315968681457428270.jpg";      // 1024 x 775

cv::Mat gradient_rgb(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c)
      image.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uchar>(c * 3), static_cast<uchar>(r * 5), 77);
  return image;
}

TEST(ImageIo, PngRoundTripsRgbExactlyAndStoresRgbOrder) {
  const cv::Mat rgb = gradient_rgb(64, 48);
  for (const int level : {0, 1, 6, 9}) {
    const std::string bytes = image::encode_png(rgb, level);
    const cv::Mat back = image::decode_png(bytes, "mem");
    ASSERT_EQ(back.type(), CV_8UC3);
    EXPECT_EQ(cv::norm(rgb, back, cv::NORM_INF), 0.0) << level;
  }
  // OpenCV itself reads BGR: the red channel of our RGB pixel must come back in its slot 2.
  const std::string bytes = image::encode_png(rgb);
  const cv::Mat bgr =
      cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data())),
                   cv::IMREAD_UNCHANGED);
  EXPECT_EQ(bgr.at<cv::Vec3b>(10, 20), cv::Vec3b(77, 50, 60));
}

TEST(ImageIo, PngKeepsGrayAndRgba) {
  // Gray with many values stays 8-bit gray (palette only pays off below 8 bits per pixel).
  cv::Mat gray(10, 12, CV_8UC1, cv::Scalar(200));
  for (int c = 0; c < 12; ++c) {  // 26 values in all
    gray.at<uchar>(5, c) = static_cast<uchar>(10 * c);
    gray.at<uchar>(6, c) = static_cast<uchar>(10 * c + 5);
  }
  gray.at<uchar>(3, 4) = 7;
  const std::string gray_png = image::encode_png(gray);
  EXPECT_EQ(static_cast<unsigned char>(gray_png.at(25)), 0);  // colour type gray
  const cv::Mat gray_back = image::decode_png(gray_png, "mem");
  ASSERT_EQ(gray_back.type(), CV_8UC1);
  EXPECT_EQ(gray_back.at<uchar>(3, 4), 7);
  EXPECT_EQ(cv::norm(image::decode_gray_png(gray_png, "mem"), gray, cv::NORM_INF), 0.0);
  cv::Mat rgba(5, 6, CV_8UC4, cv::Scalar(1, 2, 3, 4));
  const cv::Mat rgba_back = image::decode_png(image::encode_png(rgba), "mem");
  ASSERT_EQ(rgba_back.type(), CV_8UC4);
  EXPECT_EQ(rgba_back.at<cv::Vec4b>(2, 2), cv::Vec4b(1, 2, 3, 4));
}

// IHDR fields of a PNG: {bit depth, colour type}.
std::pair<int, int> png_layout(const std::string& png) {
  return {static_cast<unsigned char>(png.at(24)), static_cast<unsigned char>(png.at(25))};
}

cv::Mat cv_decode(const std::string& png) {
  return cv::imdecode(cv::Mat(1, static_cast<int>(png.size()), CV_8UC1, const_cast<char*>(png.data())),
                      cv::IMREAD_UNCHANGED);
}

// A validity-mask-like image: 255 observed, 128 filled, 0 never, with ragged edges and speckle,
// at the canvas's odd width (2-bit rows end in a partial byte).
cv::Mat mask_like(int size) {
  cv::Mat mask(size, size, CV_8UC1, cv::Scalar(0));
  cv::RNG rng(7);
  for (int r = 0; r < size; ++r)
    for (int c = 0; c < size; ++c) {
      const double d = std::hypot(r - size / 2.0, c - size / 2.0) + 6.0 * std::sin(0.05 * c);
      if (d < 0.42 * size) mask.at<uchar>(r, c) = rng.uniform(0, 50) == 0 ? 128 : 255;
    }
  return mask;
}

TEST(ImageIo, FewColourImagesAreStoredAsPalettePngsWithTheSamePixels) {
  // The mask: three gray values -> 2-bit palette; gray again through decode_gray_png.
  const cv::Mat mask = mask_like(2001);
  const std::string mask_png = image::encode_png(mask);
  EXPECT_EQ(png_layout(mask_png), std::make_pair(2, 3));
  EXPECT_EQ(cv::norm(image::decode_gray_png(mask_png, "mask"), mask, cv::NORM_INF), 0.0);
  const cv::Mat as_rgb = image::decode_png(mask_png, "mask");  // what readers that expand get
  ASSERT_EQ(as_rgb.type(), CV_8UC3);
  cv::Mat channel;
  cv::extractChannel(as_rgb, channel, 1);
  EXPECT_EQ(cv::norm(channel, mask, cv::NORM_INF), 0.0);
  EXPECT_EQ(mask_png, image::encode_png(mask));  // deterministic

  // An RGB image of 5 colours -> 4-bit palette; cv::imdecode expands it to BGR as usual.
  cv::Mat rgb(37, 53, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Vec3b colours[5] = {{0, 0, 0}, {100, 100, 100}, {169, 169, 169}, {250, 210, 1}, {255, 0, 0}};
  for (int r = 0; r < rgb.rows; ++r)
    for (int c = 0; c < rgb.cols; ++c) rgb.at<cv::Vec3b>(r, c) = colours[(r * 7 + c / 3) % 5];
  const std::string rgb_png = image::encode_png(rgb);
  EXPECT_EQ(png_layout(rgb_png), std::make_pair(4, 3));
  EXPECT_EQ(cv::norm(image::decode_png(rgb_png, "rgb"), rgb, cv::NORM_INF), 0.0);
  EXPECT_EQ(cv_decode(rgb_png).at<cv::Vec3b>(0, 9), cv::Vec3b(1, 210, 250));  // BGR of (250, 210, 1)
  EXPECT_THROW(image::decode_gray_png(rgb_png, "rgb"), Error);                // not gray

  // 256 colours still fit a palette, 257 do not.
  cv::Mat ramp(2, 257, CV_8UC3);
  for (int c = 0; c < 257; ++c)
    ramp.at<cv::Vec3b>(0, c) = ramp.at<cv::Vec3b>(1, c) = cv::Vec3b(c % 256, c / 256, 9);
  EXPECT_EQ(png_layout(image::encode_png(ramp)), std::make_pair(8, 2));
  EXPECT_EQ(png_layout(image::encode_png(ramp.colRange(0, 256))), std::make_pair(8, 3));
  EXPECT_EQ(cv::norm(image::decode_png(image::encode_png(ramp), "ramp"), ramp, cv::NORM_INF), 0.0);
  EXPECT_EQ(png::distinct_colours(ramp), 257);
}

TEST(ImageIo, EveryFilterAndLevelIsLossless) {
  const cv::Mat rgb = gradient_rgb(61, 17);
  cv::Mat wide(9, 11, CV_16UC1);
  for (int r = 0; r < wide.rows; ++r)
    for (int c = 0; c < wide.cols; ++c)
      wide.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(r * 7001 + c * 13);
  for (const png::Filter filter : {png::Filter::None, png::Filter::Sub, png::Filter::Up, png::Filter::Average,
                                   png::Filter::Paeth, png::Filter::Adaptive})
    for (const int level : {0, 1, 6, 12}) {
      png::EncodeOptions options;
      options.level = level;
      options.filter = filter;
      options.palette_filter = filter;
      SCOPED_TRACE(::testing::Message() << "filter " << static_cast<int>(filter) << " level " << level);
      EXPECT_EQ(cv::norm(image::decode_png(png::encode(rgb, options), "rgb"), rgb, cv::NORM_INF), 0.0);
      EXPECT_EQ(cv::norm(image::decode_gray_png(png::encode(mask_like(33), options), "m"), mask_like(33),
                         cv::NORM_INF),
                0.0);
      const cv::Mat wide_back = image::decode_png(png::encode(wide, options), "16-bit");
      ASSERT_EQ(wide_back.type(), CV_16UC1);
      EXPECT_EQ(cv::norm(wide_back, wide, cv::NORM_INF), 0.0);
    }
}

TEST(ImageIo, JpegRoundTripIsCloseAndDeterministic) {
  cv::Mat rgb(64, 80, CV_8UC3, cv::Scalar(200, 30, 40));
  const std::string a = image::encode_jpeg(rgb, 90);
  EXPECT_EQ(a, image::encode_jpeg(rgb, 90));
  EXPECT_EQ(image::jpeg_size(a, "mem"), cv::Size(80, 64));
  const cv::Mat back = image::decode_jpeg(a, "mem");
  ASSERT_EQ(back.type(), CV_8UC3);
  const cv::Vec3b p = back.at<cv::Vec3b>(30, 40);
  EXPECT_NEAR(p[0], 200, 4);
  EXPECT_NEAR(p[1], 30, 4);
  EXPECT_NEAR(p[2], 40, 4);
  cv::Mat gray(32, 32, CV_8UC1, cv::Scalar(123));
  const cv::Mat gray_back = image::decode_jpeg(image::encode_jpeg(gray, 95), "mem");
  EXPECT_NEAR(gray_back.at<cv::Vec3b>(5, 5)[0], 123, 2);
}

TEST(ImageIo, RealCameraJpegsDecodeAtEveryScale) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const auto front = data / "tbv_camera_samples" / kFrontJpeg;
  const std::string bytes = read_file(front);
  EXPECT_EQ(image::jpeg_size(bytes, front.string()), cv::Size(1550, 2048));
  const cv::Mat full = image::read_jpeg(front);
  EXPECT_EQ(full.size(), cv::Size(1550, 2048));
  EXPECT_EQ(image::decode_jpeg(bytes, "front", 2).size(), cv::Size(775, 1024));
  EXPECT_EQ(image::decode_jpeg(bytes, "front", 4).size(), cv::Size(388, 512));  // ceil(1550 / 4)
  EXPECT_EQ(image::decode_jpeg(bytes, "front", 8).size(), cv::Size(194, 256));
  EXPECT_EQ(image::read_image(data / "tbv_camera_samples" / kRearJpeg).size(), cv::Size(1024, 775));
  EXPECT_GT(cv::mean(full)[0], 10.0);  // a real daylight image, not black
}

TEST(ImageIo, CorruptDataIsAnErrorNamingTheSource) {
  const std::string jpeg = image::encode_jpeg(gradient_rgb(64, 64), 90);
  EXPECT_THROW(image::decode_jpeg("garbage!", "x.jpg"), Error);
  EXPECT_THROW(image::decode_jpeg("", "x.jpg"), Error);
  EXPECT_THROW(image::decode_jpeg(jpeg.substr(0, jpeg.size() / 2), "x.jpg"), Error);
  EXPECT_THROW(image::decode_jpeg(jpeg, "x.jpg", 3), Error);
  try {
    image::decode_jpeg(jpeg.substr(0, 40), "cam/x.jpg");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "cam/x.jpg");
  }
  const std::string png = image::encode_png(gradient_rgb(64, 64));
  EXPECT_THROW(image::decode_png("not a png", "x.png"), Error);
  EXPECT_THROW(image::decode_png(png.substr(0, png.size() / 2), "x.png"), Error);
  EXPECT_THROW(image::encode_png(cv::Mat(), 1), Error);
  EXPECT_THROW(image::encode_png(gradient_rgb(4, 4), 13), Error);
  EXPECT_THROW(image::encode_jpeg(gradient_rgb(4, 4), 0), Error);
}

TEST(ImageIo, WritesAtomicallyAndReadsByExtension) {
  testing::ScratchDir dir;
  const cv::Mat rgb = gradient_rgb(30, 20);
  image::write_png(dir / "sub/a.png", rgb);
  EXPECT_EQ(cv::norm(image::read_image(dir / "sub/a.png"), rgb, cv::NORM_INF), 0.0);
  image::write_jpeg(dir / "b.JPG", rgb, 95);
  EXPECT_EQ(image::read_image(dir / "b.JPG").size(), cv::Size(30, 20));
  EXPECT_THROW(image::read_image(dir / "c.bmp"), Error);
  EXPECT_THROW(image::read_image(dir / "missing.png"), Error);
}

}  // namespace
}  // namespace tbv
