#include "ortho/ego_mask.h"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>

#include "core/error.h"
#include "core/files.h"

namespace tbv {

namespace {
constexpr int kShift = 8;  // fixed-point fraction bits for cv::fillPoly
}

cv::Mat EgoMaskPolygon::rasterize(cv::Size size) const {
  TBV_CHECK(image_width > 0 && image_height > 0, camera, "mask image size must be positive");
  const double sx = static_cast<double>(size.width) / image_width;
  const double sy = static_cast<double>(size.height) / image_height;
  TBV_CHECK(std::abs(sx / sy - 1.0) < 0.01, camera, "mask drawn for {}x{} cannot be applied to a {}x{} image",
            image_width, image_height, size.width, size.height);
  std::vector<cv::Point> points;
  points.reserve(polygon.size());
  for (const Eigen::Vector2d& p : polygon)
    points.emplace_back(static_cast<int>(std::lround(p.x() * sx * (1 << kShift))),
                        static_cast<int>(std::lround(p.y() * sy * (1 << kShift))));
  cv::Mat mask(size, CV_8U, cv::Scalar(0));
  const std::vector<std::vector<cv::Point>> polys{points};
  cv::fillPoly(mask, polys, cv::Scalar(255), cv::LINE_8, kShift);
  cv::polylines(mask, polys, true, cv::Scalar(255), 1, cv::LINE_8, kShift);
  return mask;
}

EgoMaskPolygon load_ego_mask(const std::filesystem::path& path) {
  const std::string where = path.string();
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(read_file(path));
  } catch (const nlohmann::json::exception& e) {
    fail(where, "not valid JSON ({})", e.what());
  }
  EgoMaskPolygon mask;
  try {
    mask.camera = json.at("camera").get<std::string>();
    mask.image_width = json.at("image_width").get<int>();
    mask.image_height = json.at("image_height").get<int>();
    for (const auto& p : json.at("polygon")) {
      TBV_CHECK(p.is_array() && p.size() == 2, where, "a polygon vertex must be [u, v]");
      mask.polygon.emplace_back(p[0].get<double>(), p[1].get<double>());
    }
  } catch (const nlohmann::json::exception& e) {
    fail(where, "bad mask file ({})", e.what());
  }
  TBV_CHECK(mask.polygon.size() >= 3, where, "the polygon needs at least 3 vertices");
  TBV_CHECK(mask.image_width > 0 && mask.image_height > 0, where,
            "image_width and image_height must be positive");
  for (const auto& p : mask.polygon) TBV_CHECK(p.allFinite(), where, "a polygon vertex is not finite");
  return mask;
}

std::map<std::string, EgoMaskPolygon> load_ego_masks(const std::filesystem::path& dir,
                                                     const std::vector<std::string>& cameras) {
  std::map<std::string, EgoMaskPolygon> masks;
  if (dir.empty()) return masks;
  for (const std::string& camera : cameras) {
    const auto path = dir / (camera + ".json");
    if (std::filesystem::exists(path)) masks.emplace(camera, load_ego_mask(path));
  }
  return masks;
}

}  // namespace tbv
