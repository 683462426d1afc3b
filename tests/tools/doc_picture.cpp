// tbv_doc_picture: the two documentation pictures that no stage writes (the others come from
// the stages' previews; scripts/make-doc-images.sh runs them all).
//   map-raster   LOG_DIR OUT.png  the map raster of a real AV2 log around its first pose, 500 px
//   ring-cameras LOG_DIR OUT.png  the seven ring cameras of a log at their middle image, as
//                                 they sit on the car (front centre large, rear cameras below)
#include <CLI/CLI.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "core/error.h"
#include "formats/image_io.h"
#include "log/calibration.h"
#include "map/local_map.h"
#include "map/vector_map.h"
#include "render/bev_canvas.h"
#include "render/map_rasterizer.h"

namespace fs = std::filesystem;

namespace tbv {
namespace {

fs::path log_map_file(const fs::path& log_dir) {
  for (const auto& entry : fs::directory_iterator(log_dir / "map")) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("log_map_archive_", 0) == 0 && entry.path().extension() == ".json") return entry.path();
  }
  fail(log_dir.string(), "no map/log_map_archive_*.json");
}

/// The full 2001 px raster (the default canvas) at the first pose, downscaled so the page shows
/// the whole 40 m window.
void write_map_raster(const fs::path& log_dir, const fs::path& out) {
  const PoseTable poses = read_pose_table(log_dir / "city_SE3_egovehicle.feather");
  TBV_CHECK(poses.size() > 0, log_dir.string(), "the log has no poses");
  const Eigen::Vector2d first_pose = poses.poses().front().translation().head<2>();
  const VectorMap map = VectorMap::load_file(log_map_file(log_dir));
  const cv::Mat raster = MapRasterizer().render(LocalMap::build(map, first_pose), BevCanvas(first_pose));
  cv::Mat preview;
  cv::resize(raster, preview, cv::Size(500, 500), 0, 0, cv::INTER_AREA);
  image::write_png(out, preview, 9);
}

/// The camera's image at the middle of its timestamps, resized to w x h.
cv::Mat middle_image(const fs::path& cameras_dir, const std::string& camera, int w, int h) {
  std::vector<std::int64_t> stamps;  // the images are <timestamp_ns>.jpg
  for (const auto& entry : fs::directory_iterator(cameras_dir / camera))
    stamps.push_back(std::stoll(entry.path().stem().string()));
  TBV_CHECK(!stamps.empty(), (cameras_dir / camera).string(), "no images");
  std::sort(stamps.begin(), stamps.end());
  const fs::path middle = cameras_dir / camera / (std::to_string(stamps[stamps.size() / 2]) + ".jpg");
  cv::Mat out;
  cv::resize(image::read_jpeg(middle), out, cv::Size(w, h), 0, 0, cv::INTER_AREA);
  return out;
}

void write_ring_cameras(const fs::path& log_dir, const fs::path& out) {
  const fs::path cams = log_dir / "sensors" / "cameras";
  const int sw = 192, sh = 145, fw = 220, fh = 2 * sh;  // side cameras, front centre
  cv::Mat canvas(fh, 4 * sw + fw, CV_8UC3, cv::Scalar(255, 255, 255));
  const auto place = [&](const std::string& camera, int x, int y, int w, int h) {
    middle_image(cams, camera, w, h).copyTo(canvas(cv::Rect(x, y, w, h)));
  };
  place("ring_side_left", 0, 0, sw, sh);
  place("ring_front_left", sw, 0, sw, sh);
  place("ring_front_center", 2 * sw, 0, fw, fh);
  place("ring_front_right", 2 * sw + fw, 0, sw, sh);
  place("ring_side_right", 3 * sw + fw, 0, sw, sh);
  place("ring_rear_left", 0, sh, sw, sh);
  place("ring_rear_right", 3 * sw + fw, sh, sw, sh);
  image::write_png(out, canvas, 9);
}

}  // namespace
}  // namespace tbv

int main(int argc, char** argv) {
  CLI::App app{"tbv_doc_picture: documentation pictures no stage writes (scripts/make-doc-images.sh)"};
  app.require_subcommand(1);
  std::string log_dir, out;
  for (const auto& [name, help] :
       {std::pair{"map-raster", "the map raster of a real AV2 log around its first pose (500 px)"},
        std::pair{"ring-cameras", "the seven ring cameras of a log at their middle image"}}) {
    CLI::App* sub = app.add_subcommand(name, help);
    sub->add_option("log_dir", log_dir, "the log folder")->required();
    sub->add_option("out", out, "the PNG to write")->required();
  }
  CLI11_PARSE(app, argc, argv);
  try {
    if (app.got_subcommand("map-raster"))
      tbv::write_map_raster(log_dir, out);
    else
      tbv::write_ring_cameras(log_dir, out);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tbv_doc_picture: %s\n", e.what());
    return 1;
  }
}
