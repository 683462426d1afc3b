// End to end on a simulated log: tbv-simulate -> tbv-ingest -> tbv-groundmesh -> tbv-ortho
// (configs/test.yaml). Checks coverage after warm-up and that painted lines in the map are bright
// in the orthoimage (map polylines sampled through the same BevCanvas). Skips when the
// executables are not built (they are separate targets).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

#include "core/files.h"
#include "formats/image_io.h"
#include "geometry/polyline.h"
#include "log/ingest_shard.h"
#include "map/vector_map.h"
#include "render/bev_canvas.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;

fs::path find_map_file(const fs::path& log_dir) {
  for (const auto& entry : fs::directory_iterator(log_dir / "map"))
    if (entry.path().filename().string().rfind("log_map_archive_", 0) == 0) return entry.path();
  return {};
}

TEST(OrthoStageEndToEnd, SimulatedLogIsCoveredAndShowsThePaint) {
  const fs::path bin = testing::binary_dir() / "bin";
  for (const char* exe : {"tbv-simulate", "tbv-ingest", "tbv-groundmesh", "tbv-ortho"})
    if (!fs::exists(bin / exe)) GTEST_SKIP() << exe << " is not built";
  const testing::ScratchDir scratch;
  const fs::path logs = scratch / "logs", out = scratch / "out";
  const fs::path config = testing::source_dir() / "configs" / "test.yaml";
  const auto sim = testing::run_command((bin / "tbv-simulate").string() + " --out " + logs.string() +
                                        " --duration 4 --threads 2 2>/dev/null");
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const std::string log_id = testing::last_line(sim.output);
  const fs::path log_dir = logs / log_id;
  ASSERT_TRUE(fs::is_directory(log_dir)) << log_id;
  for (const char* stage : {"tbv-ingest", "tbv-groundmesh", "tbv-ortho"}) {
    const auto run =
        testing::run_command((bin / stage).string() + " --config " + config.string() + " --out " +
                             out.string() + " --threads 2 " + log_dir.string() + " 2>&1");
    ASSERT_EQ(run.exit_code, 0) << stage << ":\n" << run.output;
  }
  const fs::path ortho = out / log_id / "ortho";
  const auto frames = nlohmann::json::parse(read_file(ortho / "frames.json"));
  ASSERT_GE(frames.at("frames").size(), 2u);
  int warmed = 0;
  for (const auto& f : frames.at("frames")) {
    EXPECT_TRUE(fs::exists(ortho / f.at("sensor").get<std::string>()));
    EXPECT_TRUE(fs::exists(ortho / f.at("valid").get<std::string>()));
    if (!f.at("warmed_up").get<bool>()) continue;
    ++warmed;
    // The canvas corners can lie outside the known ground (the simulator's raster is NaN away
    // from the road): coverage is measured on the ground the mesh has.
    EXPECT_GT(f.at("valid_of_ground_fraction").get<double>(), 0.80) << f.dump();
  }
  EXPECT_GE(warmed, 1);

  // Paint: single solid lines of the map, sampled every 5 cm within 15 m of the last frame.
  const IngestShard shard = load_ingest_shard(out / log_id / "ingest");
  const ShardFrame& frame = shard.frames.back();
  const BevCanvas canvas(Eigen::Vector2d(frame.city_SE3_ego.tx, frame.city_SE3_ego.ty));
  const cv::Mat rgb = image::read_image(ortho / fmt::format("{}.sensor.jpg", frame.timestamp_ns));
  const fs::path valid_path = ortho / fmt::format("{}.valid.png", frame.timestamp_ns);
  const cv::Mat valid = image::decode_gray_png(read_file(valid_path), valid_path.string());
  ASSERT_EQ(valid.type(), CV_8U);
  const VectorMap map = VectorMap::load_file(find_map_file(log_dir));
  auto brightness = [&](const cv::Point& p) {
    const cv::Vec3b& c = rgb.at<cv::Vec3b>(p);
    return (c[0] + c[1] + c[2]) / 3.0;
  };
  double paint_sum = 0.0, all_sum = 0.0;
  int paint_n = 0, all_n = 0;
  for (const LaneSegment& lane : map.lane_segments)
    for (const auto& [boundary, mark] :
         {std::pair{&lane.left_boundary, lane.left_mark}, std::pair{&lane.right_boundary, lane.right_mark}}) {
      if (mark != LaneMarkType::SolidWhite && mark != LaneMarkType::SolidYellow) continue;
      const Polyline3 samples = resample_by_arc_length(*boundary, 400);
      for (const Eigen::Vector3d& s : samples) {
        if ((s.head<2>() - canvas.centre()).lpNorm<Eigen::Infinity>() > 15.0) continue;
        const cv::Point p = BevCanvas::pixel_index(canvas.city_to_pixel(s.head<2>()));
        if (valid.at<std::uint8_t>(p) != 255) continue;
        paint_sum += brightness(p);
        ++paint_n;
      }
    }
  for (int r = 0; r < rgb.rows; r += 7)
    for (int c = 0; c < rgb.cols; c += 7)
      if (valid.at<std::uint8_t>(r, c) == 255) {
        all_sum += brightness({c, r});
        ++all_n;
      }
  ASSERT_GT(paint_n, 50);
  ASSERT_GT(all_n, 1000);
  const double paint = paint_sum / paint_n, overall = all_sum / all_n;
  EXPECT_GT(paint, overall + 40.0) << "paint " << paint << " vs all observed " << overall << " (" << paint_n
                                   << " paint samples)";
}

}  // namespace
}  // namespace tbv
