// The corner-alignment helper of the ego-view accuracy (accuracy/ego_accuracy.h) on synthetic masks
// with known sub-pixel shifts.
#include "accuracy/ego_accuracy.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>

namespace tbv {
namespace {

/// A crosswalk corner as the renderer fills it (pixel centres inside, no anti-aliasing): the
/// region y >= cy + 0.2 (x - cx), x >= cx + 0.3 (y - cy), corner at (cx, cy) in pixel-index
/// coordinates of an n x n image. Both edges are slanted, as in a perspective view, so the
/// rasterised mask still encodes a sub-pixel corner position.
cv::Mat corner_mask(int n, double cx, double cy) {
  cv::Mat m = cv::Mat::zeros(n, n, CV_8U);
  for (int r = 0; r < n; ++r)
    for (int c = 0; c < n; ++c)
      if (r >= cy + 0.2 * (c - cx) && c >= cx + 0.3 * (r - cy)) m.at<std::uint8_t>(r, c) = 255;
  return m;
}

struct Case {
  double dx, dy;
};

TEST(EgoAccuracyAlignMasks, RecoversAKnownSubPixelShiftOfACorner) {
  constexpr int kWindow = 64, kSearch = 12;
  const double cx = 31.2, cy = 30.7;  // truth corner in the window
  const cv::Mat truth = corner_mask(kWindow, cx, cy);
  const cv::Mat care(kWindow, kWindow, CV_8U, cv::Scalar(255));
  for (const Case& k : {Case{2.5, 0.0}, Case{-1.3, 2.1}, Case{0.0, 0.0}, Case{4.6, -3.4}}) {
    // The rendered window is grown by kSearch: the truth corner sits at (cx, cy) + kSearch there,
    // the rendered one k further.
    const cv::Mat rendered = corner_mask(kWindow + 2 * kSearch, cx + kSearch + k.dx, cy + kSearch + k.dy);
    const MaskShift s = align_masks(rendered, truth, care, kSearch, 1.5);
    ASSERT_TRUE(s.ok);
    EXPECT_NEAR(s.dx, k.dx, 0.3) << k.dx << ", " << k.dy;
    EXPECT_NEAR(s.dy, k.dy, 0.3) << k.dx << ", " << k.dy;
    EXPECT_NEAR(std::hypot(s.dx, s.dy), std::hypot(k.dx, k.dy), 0.3);
  }
}

TEST(EgoAccuracyAlignMasks, IgnoresPixelsOutsideCare) {
  constexpr int kWindow = 64, kSearch = 12;
  const cv::Mat truth = corner_mask(kWindow, 30.0, 30.0);
  cv::Mat rendered = corner_mask(kWindow + 2 * kSearch, 30.0 + kSearch + 2.5, 30.0 + kSearch);
  // A white line crossing the rendered window (crosswalk-coloured) outside the corner, masked out.
  cv::line(rendered, cv::Point(0, 10 + kSearch), cv::Point(kWindow + 2 * kSearch - 1, 10 + kSearch),
           cv::Scalar(255), 3);
  cv::Mat care(kWindow, kWindow, CV_8U, cv::Scalar(255));
  care.rowRange(0, 20).setTo(0);
  const MaskShift s = align_masks(rendered, truth, care, kSearch, 1.5);
  ASSERT_TRUE(s.ok);
  EXPECT_NEAR(s.dx, 2.5, 0.3);
  EXPECT_NEAR(s.dy, 0.0, 0.3);
}

TEST(EgoAccuracyAlignMasks, RefusesAShiftBeyondTheSearch) {
  const cv::Mat truth = corner_mask(32, 15.0, 15.0);
  const cv::Mat rendered = corner_mask(32 + 8, 15.0 + 4 + 9.0, 15.0 + 4);
  const MaskShift s = align_masks(rendered, truth, cv::Mat(32, 32, CV_8U, cv::Scalar(255)), 4, 1.0);
  EXPECT_FALSE(s.ok);
  EXPECT_FALSE(align_masks(rendered, truth, cv::Mat::zeros(32, 32, CV_8U), 4, 1.0).ok);  // no care pixel
}

}  // namespace
}  // namespace tbv
