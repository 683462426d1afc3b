#include "ortho/hole_fill.h"

#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include <array>
#include <cstdint>
#include <vector>

#include "core/error.h"

namespace tbv {
namespace {

struct PendingPixel {
  int row = 0, col = 0;
};

/// Pixels of the closing that are not observed, in row-major order.
std::vector<PendingPixel> hole_pixels(const cv::Mat& valid, int max_px) {
  cv::Mat observed = valid == kValidObserved;
  cv::Mat closed;
  const cv::Mat kernel = cv::getStructuringElement(cv::MORPH_RECT, cv::Size(2 * max_px + 1, 2 * max_px + 1));
  // Border value 0: the canvas edge counts as unobserved, so the closing never reaches past it.
  cv::morphologyEx(observed, closed, cv::MORPH_CLOSE, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT,
                   cv::Scalar(0));
  std::vector<PendingPixel> pending;
  for (int r = 0; r < valid.rows; ++r) {
    const auto* c = closed.ptr<std::uint8_t>(r);
    const auto* o = observed.ptr<std::uint8_t>(r);
    for (int col = 0; col < valid.cols; ++col)
      if (c[col] != 0 && o[col] == 0) pending.push_back({r, col});
  }
  return pending;
}

}  // namespace

std::size_t fill_holes(cv::Mat& rgb, cv::Mat& valid, int max_px) {
  TBV_CHECK(rgb.type() == CV_8UC3 && valid.type() == CV_8U && rgb.size() == valid.size(), "fill_holes",
            "need CV_8UC3 colour and CV_8U mask of one size");
  if (max_px <= 0) return 0;
  std::vector<PendingPixel> pending = hole_pixels(valid, max_px);
  cv::Mat known = valid != kValidNever;  // 255 for observed (and, pass by pass, filled)
  std::size_t filled = 0;
  std::vector<std::array<std::uint8_t, 4>> result(pending.size());  // rgb + "resolved" flag
  for (int pass = 0; pass <= 2 * max_px + 1 && !pending.empty(); ++pass) {
    oneapi::tbb::parallel_for(std::size_t{0}, pending.size(), [&](std::size_t i) {
      const PendingPixel p = pending[i];
      int sum[3] = {0, 0, 0}, n = 0;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int r = p.row + dr, c = p.col + dc;
          if ((dr == 0 && dc == 0) || r < 0 || c < 0 || r >= rgb.rows || c >= rgb.cols) continue;
          if (known.at<std::uint8_t>(r, c) == 0) continue;
          const cv::Vec3b& v = rgb.at<cv::Vec3b>(r, c);
          for (int k = 0; k < 3; ++k) sum[k] += v[k];
          ++n;
        }
      result[i][3] = n > 0 ? 1 : 0;
      for (int k = 0; k < 3; ++k) result[i][k] = n > 0 ? static_cast<std::uint8_t>((sum[k] + n / 2) / n) : 0;
    });
    // Apply serially in a second step, so each pass reads only the previous pass's pixels.
    std::vector<PendingPixel> still;
    std::vector<std::array<std::uint8_t, 4>> next;
    for (std::size_t i = 0; i < pending.size(); ++i) {
      const PendingPixel p = pending[i];
      if (result[i][3] == 0) {
        still.push_back(p);
        continue;
      }
      rgb.at<cv::Vec3b>(p.row, p.col) = cv::Vec3b(result[i][0], result[i][1], result[i][2]);
      valid.at<std::uint8_t>(p.row, p.col) = kValidFilled;
      known.at<std::uint8_t>(p.row, p.col) = 255;
      ++filled;
    }
    pending.swap(still);
    result.assign(pending.size(), {0, 0, 0, 0});
  }
  return filled;
}

}  // namespace tbv
