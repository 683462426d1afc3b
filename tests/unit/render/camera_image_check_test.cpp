// The checks every camera image of the corpus passes (image::decode_camera_jpeg) and the
// images.bad_image policy.
#include <gtest/gtest.h>

#include "core/bad_images.h"
#include "core/config.h"
#include "core/error.h"
#include "formats/camera_image.h"
#include "formats/image_io.h"

namespace tbv {
namespace {

// A textured image, so that truncating its JPEG cuts real entropy-coded data.
std::string camera_jpeg(int width, int height) {
  cv::Mat image(height, width, CV_8UC3);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c)
      image.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uchar>((c * 7 + r * 3) % 251),
                                            static_cast<uchar>((c * c + r) % 253), static_cast<uchar>(r * 5));
  return image::encode_jpeg(image, 90);
}

std::string problem_of(const std::string& bytes, cv::Size calibrated, bool scaled_ok, int scale) {
  try {
    image::decode_camera_jpeg(bytes, "cams/f/1.jpg", calibrated, scaled_ok, scale);
  } catch (const Error& e) {
    EXPECT_EQ(e.where(), "cams/f/1.jpg");
    return e.problem();
  }
  return "";
}

TEST(CameraImageCheck, ACompleteImageOfTheCalibratedSizeDecodesAtEveryScale) {
  const std::string jpeg = camera_jpeg(160, 96);
  for (const int scale : {1, 2, 4, 8}) {
    const cv::Mat rgb = image::decode_camera_jpeg(jpeg, "x.jpg", {160, 96}, false, scale);
    EXPECT_EQ(rgb.size(), cv::Size(160 / scale, 96 / scale));
  }
}

TEST(CameraImageCheck, TruncatedDataIsAnErrorEvenAtOneEighthScale) {
  const std::string jpeg = camera_jpeg(160, 96);
  for (const std::size_t keep : {jpeg.size() / 2, jpeg.size() - 2}) {  // half; only the EOI marker lost
    for (const int scale : {1, 8}) {
      const std::string problem = problem_of(jpeg.substr(0, keep), {160, 96}, false, scale);
      EXPECT_NE(problem.find("corrupt JPEG data"), std::string::npos)
          << keep << " 1/" << scale << ": " << problem;
    }
  }
}

TEST(CameraImageCheck, NonJpegContentAndEmptyFilesAreErrors) {
  const std::string png = image::encode_png(cv::Mat(8, 8, CV_8UC3, cv::Scalar(1, 2, 3)));
  EXPECT_EQ(problem_of(png, {8, 8}, false, 1), "not a JPEG (no SOI marker)");
  EXPECT_EQ(problem_of("", {8, 8}, false, 1), "not a JPEG (0 bytes)");
}

TEST(CameraImageCheck, ASizeOtherThanTheCalibrationIsAnError) {
  const std::string jpeg = camera_jpeg(160, 96);
  EXPECT_EQ(problem_of(jpeg, {320, 192}, false, 1),
            "image is 160x96 but the camera is calibrated at 320x192");
  // A uniform rescale is accepted where intrinsics are rescaled (ortho), a distorted one is not.
  EXPECT_EQ(problem_of(jpeg, {320, 192}, true, 1), "");
  EXPECT_EQ(image::check_camera_jpeg_header(jpeg, "x", {320, 192}, true), cv::Size(160, 96));
  EXPECT_EQ(problem_of(jpeg, {320, 240}, true, 1),
            "image is 160x96, not a uniform rescale of the calibrated 320x240");
}

TEST(BadImagePolicy, DefaultsToFailLogAndRejectsUnknownValues) {
  EXPECT_EQ(bad_image_policy(Config::from_yaml("viewpoint: both\n", "c.yaml")), BadImagePolicy::FailLog);
  EXPECT_EQ(bad_image_policy(Config::from_yaml("images:\n  bad_image: skip\n", "c.yaml")),
            BadImagePolicy::Skip);
  EXPECT_EQ(bad_image_policy(Config::from_yaml("images:\n  bad_image: fail_log\n", "c.yaml")),
            BadImagePolicy::FailLog);
  try {
    bad_image_policy(Config::from_yaml("images:\n  bad_image: ignore\n", "c.yaml"));
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()),
              "c.yaml: key 'images.bad_image' must be fail_log or skip, got \"ignore\"");
  }
}

TEST(BadImagePolicy, SkippedImagesAreCountedAndListedInPathOrder) {
  SkippedImages skipped;
  skipped.add("b.jpg", "corrupt");
  skipped.add("a.jpg", "not a JPEG");
  nlohmann::json summary = {{"frames", 3}};
  skipped.add_to_summary(summary);
  EXPECT_EQ(summary["images_bad"], 2);
  EXPECT_EQ(summary["bad_images"][0]["path"], "a.jpg");
  EXPECT_EQ(summary["bad_images"][1]["error"], "corrupt");
  EXPECT_EQ(summary["frames"], 3);
}

}  // namespace
}  // namespace tbv
