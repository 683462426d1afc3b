#include "egoview/depth_map.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <limits>

namespace tbv {
namespace {

constexpr float kEmpty = std::numeric_limits<float>::infinity();

/// One pyramid level: weighted depth sums' means and their saturated weights.
struct Level {
  cv::Mat value;   // CV_32F
  cv::Mat weight;  // CV_32F in [0, 1]
};

Level pull(const Level& fine) {
  const int rows = (fine.value.rows + 1) / 2, cols = (fine.value.cols + 1) / 2;
  Level coarse{cv::Mat(rows, cols, CV_32F, 0.0f), cv::Mat(rows, cols, CV_32F, 0.0f)};
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      double sum = 0.0, w = 0.0;
      for (int dr = 0; dr < 2; ++dr) {
        const int fr = 2 * r + dr;
        if (fr >= fine.value.rows) continue;
        const float* fv = fine.value.ptr<float>(fr);
        const float* fw = fine.weight.ptr<float>(fr);
        for (int dc = 0; dc < 2; ++dc) {
          const int fc = 2 * c + dc;
          if (fc >= fine.value.cols) continue;
          sum += static_cast<double>(fw[fc]) * fv[fc];
          w += fw[fc];
        }
      }
      if (w > 0.0) {
        coarse.value.at<float>(r, c) = static_cast<float>(sum / w);
        coarse.weight.at<float>(r, c) = static_cast<float>(std::min(1.0, w));
      }
    }
  }
  return coarse;
}

/// Where fine index f samples the coarse level (bilinear, centres aligned, clamped at the ends).
struct Tap {
  int i0 = 0, i1 = 0;
  float a = 0.0f;  // weight of i1
};

std::vector<Tap> taps(int fine_size, int coarse_size) {
  std::vector<Tap> out(static_cast<std::size_t>(fine_size));
  for (int f = 0; f < fine_size; ++f) {
    const double x = std::clamp((f + 0.5) / 2.0 - 0.5, 0.0, coarse_size - 1.0);
    const int i0 = static_cast<int>(x);
    out[f] = {i0, std::min(i0 + 1, coarse_size - 1), static_cast<float>(x - i0)};
  }
  return out;
}

/// Fills every fine pixel whose weight is below 1 from the bilinearly up-sampled coarse level.
void push(Level& fine, const cv::Mat& coarse) {
  const std::vector<Tap> cols = taps(fine.value.cols, coarse.cols), rows = taps(fine.value.rows, coarse.rows);
  for (int r = 0; r < fine.value.rows; ++r) {
    float* v = fine.value.ptr<float>(r);
    float* w = fine.weight.ptr<float>(r);
    const float* top = coarse.ptr<float>(rows[r].i0);
    const float* bottom = coarse.ptr<float>(rows[r].i1);
    const float ay = rows[r].a;
    for (int c = 0; c < fine.value.cols; ++c) {
      if (w[c] >= 1.0f) continue;
      const Tap& t = cols[c];
      const float up = (1.0f - ay) * ((1.0f - t.a) * top[t.i0] + t.a * top[t.i1]) +
                       ay * ((1.0f - t.a) * bottom[t.i0] + t.a * bottom[t.i1]);
      v[c] = w[c] * v[c] + (1.0f - w[c]) * up;
      w[c] = 1.0f;
    }
  }
}

/// Pull-push fill of the splatted pixels (kEmpty = no sample).
cv::Mat pull_push(const cv::Mat& splat) {
  std::vector<Level> levels;
  Level base{cv::Mat(splat.size(), CV_32F, 0.0f), cv::Mat(splat.size(), CV_32F, 0.0f)};
  for (int r = 0; r < splat.rows; ++r) {
    for (int c = 0; c < splat.cols; ++c) {
      const float z = splat.at<float>(r, c);
      if (z == kEmpty) continue;
      base.value.at<float>(r, c) = z;
      base.weight.at<float>(r, c) = 1.0f;
    }
  }
  levels.push_back(std::move(base));
  while (levels.back().value.rows > 1 || levels.back().value.cols > 1) levels.push_back(pull(levels.back()));
  for (std::size_t l = levels.size() - 1; l-- > 0;) push(levels[l], levels[l + 1].value);
  return levels.front().value;
}

}  // namespace

DepthMap DepthMap::from_camera_points(const std::vector<Eigen::Vector3d>& camera_points,
                                      const PinholeCamera& camera) {
  DepthMap map;
  cv::Mat splat(camera.height(), camera.width(), CV_32F, kEmpty);
  std::vector<cv::Point> pixels;
  for (const Eigen::Vector3d& p : camera_points) {
    const ImagePoint ip = camera.project_camera(p);
    if (!camera.is_valid(ip)) continue;
    const auto pixel = camera.pixel_containing(ip);
    if (!pixel) continue;
    ++map.projected_;
    float& cell = splat.at<float>(pixel->row, pixel->col);
    if (cell == kEmpty) pixels.emplace_back(pixel->col, pixel->row);
    cell = std::min(cell, static_cast<float>(ip.z));
  }
  map.splatted_ = static_cast<int>(pixels.size());
  map.depth_ = cv::Mat(splat.size(), CV_32F, std::numeric_limits<float>::quiet_NaN());
  if (pixels.empty()) return map;
  const cv::Mat filled = pull_push(splat);
  // Support: the convex hull of the splatted pixels (filled inclusively, as griddata's hull).
  std::vector<cv::Point> hull;
  cv::convexHull(pixels, hull);
  cv::Mat mask(splat.size(), CV_8U, cv::Scalar(0));
  cv::fillConvexPoly(mask, hull, cv::Scalar(255), cv::LINE_8);
  for (const cv::Point& p : pixels) mask.at<std::uint8_t>(p) = 255;
  filled.copyTo(map.depth_, mask);
  return map;
}

DepthMap DepthMap::from_sweep(const std::vector<Eigen::Vector3f>& sweep_ego_points,
                              const SE3& image_ego_SE3_sweep_ego, const PinholeCamera& camera) {
  const SE3 camera_SE3_sweep = camera.camera_SE3_ego() * image_ego_SE3_sweep_ego;
  std::vector<Eigen::Vector3d> points;
  points.reserve(sweep_ego_points.size());
  for (const Eigen::Vector3f& p : sweep_ego_points) {
    if (!p.allFinite()) continue;
    points.push_back(camera_SE3_sweep * p.cast<double>());
  }
  return from_camera_points(points, camera);
}

long DepthMap::supported_pixels() const {
  long n = 0;
  for (int r = 0; r < depth_.rows; ++r) {
    const float* v = depth_.ptr<float>(r);
    for (int c = 0; c < depth_.cols; ++c) n += std::isfinite(v[c]) ? 1 : 0;
  }
  return n;
}

}  // namespace tbv
