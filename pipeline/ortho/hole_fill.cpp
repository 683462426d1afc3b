#include "ortho/hole_fill.h"

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <array>
#include <cmath>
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
  // OpenCV's default border for morphology is neutral (outside = 0 for the dilation, 255 for the
  // erosion): the canvas edge is a crop, not the edge of what was observed, so a gap that reaches
  // it (the sparse far rows at the crop's corners) is closed like any other, and the erosion does
  // not eat k pixels in from the edge. Nothing beyond the canvas is ever written.
  cv::morphologyEx(observed, closed, cv::MORPH_CLOSE, kernel);
  // Rows in parallel, in blocks whose lists are joined in order (row-major as a whole).
  constexpr int kBlockRows = 64;
  std::vector<std::vector<PendingPixel>> blocks(
      static_cast<std::size_t>((valid.rows + kBlockRows - 1) / kBlockRows));
  oneapi::tbb::parallel_for(std::size_t{0}, blocks.size(), [&](std::size_t b) {
    const int r0 = static_cast<int>(b) * kBlockRows;
    for (int r = r0; r < std::min(valid.rows, r0 + kBlockRows); ++r) {
      const auto* c = closed.ptr<std::uint8_t>(r);
      const auto* o = observed.ptr<std::uint8_t>(r);
      for (int col = 0; col < valid.cols; ++col)
        if (c[col] != 0 && o[col] == 0) blocks[b].push_back({r, col});
    }
  });
  std::size_t total = 0;
  for (const auto& block : blocks) total += block.size();
  std::vector<PendingPixel> pending;
  pending.reserve(total);
  for (const auto& block : blocks) pending.insert(pending.end(), block.begin(), block.end());
  return pending;
}

/// Observed pixels with an unobserved 8-neighbour or on the canvas edge, in row-major order.
std::vector<cv::Point2f> rim_points(const cv::Mat& valid) {
  std::vector<cv::Point2f> points;
  const int rows = valid.rows, cols = valid.cols;
  for (int r = 0; r < rows; ++r) {
    const auto* row = valid.ptr<std::uint8_t>(r);
    for (int c = 0; c < cols; ++c) {
      if (row[c] != kValidObserved) continue;
      bool rim = r == 0 || c == 0 || r == rows - 1 || c == cols - 1;
      for (int dr = -1; dr <= 1 && !rim; ++dr)
        for (int dc = -1; dc <= 1 && !rim; ++dc)
          rim = valid.at<std::uint8_t>(r + dr, c + dc) != kValidObserved;
      if (rim) points.emplace_back(static_cast<float>(c), static_cast<float>(r));
    }
  }
  return points;
}

/// Twice the signed area of (a, b, p), exact for integer pixel coordinates.
std::int64_t edge_function(const cv::Point& a, const cv::Point& b, const cv::Point& p) {
  return static_cast<std::int64_t>(b.x - a.x) * (p.y - a.y) -
         static_cast<std::int64_t>(b.y - a.y) * (p.x - a.x);
}

/// Fills the unobserved pixels of one triangle (integer vertices) by barycentric interpolation
/// of its vertex colours, in exact integer arithmetic, rounded half up.
std::size_t fill_triangle(cv::Mat& rgb, cv::Mat& valid, cv::Point a, cv::Point b, cv::Point c) {
  std::int64_t area = edge_function(a, b, c);
  if (area == 0) return 0;
  if (area < 0) {
    std::swap(b, c);
    area = -area;
  }
  const cv::Vec3b ca = rgb.at<cv::Vec3b>(a), cb = rgb.at<cv::Vec3b>(b), cc = rgb.at<cv::Vec3b>(c);
  const int x0 = std::max(0, std::min({a.x, b.x, c.x})),
            x1 = std::min(rgb.cols - 1, std::max({a.x, b.x, c.x}));
  const int y0 = std::max(0, std::min({a.y, b.y, c.y})),
            y1 = std::min(rgb.rows - 1, std::max({a.y, b.y, c.y}));
  std::size_t filled = 0;
  for (int y = y0; y <= y1; ++y) {
    auto* v = valid.ptr<std::uint8_t>(y);
    auto* out = rgb.ptr<cv::Vec3b>(y);
    for (int x = x0; x <= x1; ++x) {
      if (v[x] != kValidNever) continue;
      const cv::Point p(x, y);
      const std::int64_t wa = edge_function(b, c, p), wb = edge_function(c, a, p),
                         wc = edge_function(a, b, p);
      if (wa < 0 || wb < 0 || wc < 0) continue;
      for (int k = 0; k < 3; ++k) {
        const std::int64_t num = wa * ca[k] + wb * cb[k] + wc * cc[k];
        out[x][k] = static_cast<std::uint8_t>((2 * num + area) / (2 * area));
      }
      v[x] = kValidFilled;
      ++filled;
    }
  }
  return filled;
}

}  // namespace

std::size_t fill_linear_triangulation(cv::Mat& rgb, cv::Mat& valid) {
  TBV_CHECK(rgb.type() == CV_8UC3 && valid.type() == CV_8U && rgb.size() == valid.size(),
            "fill_linear_triangulation", "need CV_8UC3 colour and CV_8U mask of one size");
  const std::vector<cv::Point2f> points = rim_points(valid);
  if (points.size() < 3) return 0;
  // Subdiv2D starts from a triangle of three virtual vertices about 3x its rectangle away; a thin
  // hull triangle whose circumcircle reaches past them is never made, and its pixels would stay
  // unfilled. A rectangle 65x the canvas puts them ~200 canvas sizes away (still exact enough in
  // Subdiv2D's float vertices and double predicates).
  const int pad = 32 * std::max(rgb.cols, rgb.rows);
  cv::Subdiv2D subdiv(cv::Rect(-pad, -pad, rgb.cols + 2 * pad, rgb.rows + 2 * pad));
  subdiv.insert(points);
  std::vector<cv::Vec6f> triangles;
  subdiv.getTriangleList(triangles);  // only triangles between real points (inside the rect)
  std::size_t filled = 0;
  const auto corner = [](float x, float y) {
    return cv::Point(static_cast<int>(std::lround(x)), static_cast<int>(std::lround(y)));
  };
  for (const cv::Vec6f& t : triangles)
    filled += fill_triangle(rgb, valid, corner(t[0], t[1]), corner(t[2], t[3]), corner(t[4], t[5]));
  return filled;
}

std::size_t fill_holes(cv::Mat& rgb, cv::Mat& valid, int max_px) {
  TBV_CHECK(rgb.type() == CV_8UC3 && valid.type() == CV_8U && rgb.size() == valid.size(), "fill_holes",
            "need CV_8UC3 colour and CV_8U mask of one size");
  if (max_px <= 0) return 0;
  std::vector<PendingPixel> pending = hole_pixels(valid, max_px);
  std::size_t filled = 0;
  std::vector<std::array<std::uint8_t, 4>> result(pending.size());  // rgb + "resolved" flag
  // A pass reads the colours of the known pixels (valid != never: observed, or filled by an
  // earlier pass) and writes nothing until all its pixels are computed.
  const auto mean_of_known_neighbours = [&](PendingPixel p) {
    int sum[3] = {0, 0, 0}, n = 0;
    const auto add = [&](int r, int c) {
      if (valid.ptr<std::uint8_t>(r)[c] == kValidNever) return;
      const cv::Vec3b& v = rgb.ptr<cv::Vec3b>(r)[c];
      for (int k = 0; k < 3; ++k) sum[k] += v[k];
      ++n;
    };
    if (p.row > 0 && p.col > 0 && p.row + 1 < rgb.rows && p.col + 1 < rgb.cols) {
      for (int r = p.row - 1; r <= p.row + 1; ++r)
        for (int c = p.col - 1; c <= p.col + 1; ++c)
          if (r != p.row || c != p.col) add(r, c);
    } else {
      for (int r = std::max(0, p.row - 1); r <= std::min(rgb.rows - 1, p.row + 1); ++r)
        for (int c = std::max(0, p.col - 1); c <= std::min(rgb.cols - 1, p.col + 1); ++c)
          if (r != p.row || c != p.col) add(r, c);
    }
    std::array<std::uint8_t, 4> out{0, 0, 0, 0};
    if (n == 0) return out;
    for (int k = 0; k < 3; ++k)
      out[static_cast<std::size_t>(k)] = static_cast<std::uint8_t>((sum[k] + n / 2) / n);
    out[3] = 1;
    return out;
  };
  for (int pass = 0; pass <= 2 * max_px + 1 && !pending.empty(); ++pass) {
    oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, pending.size(), 4096),
                              [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
                                for (std::size_t i = range.begin(); i != range.end(); ++i)
                                  result[i] = mean_of_known_neighbours(pending[i]);
                              });
    // Applied in a second step, so each pass reads only the previous pass's pixels (the pixels
    // are distinct, so the writes can go in parallel); the unresolved ones stay, in order.
    oneapi::tbb::parallel_for(oneapi::tbb::blocked_range<std::size_t>(0, pending.size(), 4096),
                              [&](const oneapi::tbb::blocked_range<std::size_t>& range) {
                                for (std::size_t i = range.begin(); i != range.end(); ++i) {
                                  if (result[i][3] == 0) continue;
                                  const PendingPixel p = pending[i];
                                  rgb.ptr<cv::Vec3b>(p.row)[p.col] =
                                      cv::Vec3b(result[i][0], result[i][1], result[i][2]);
                                  valid.ptr<std::uint8_t>(p.row)[p.col] = kValidFilled;
                                }
                              });
    std::vector<PendingPixel> still;
    for (std::size_t i = 0; i < pending.size(); ++i) {
      if (result[i][3] == 0)
        still.push_back(pending[i]);
      else
        ++filled;
    }
    pending.swap(still);
    result.assign(pending.size(), {0, 0, 0, 0});
  }
  return filled;
}

}  // namespace tbv
