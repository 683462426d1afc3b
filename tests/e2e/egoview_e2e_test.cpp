// End to end on a simulated log: tbv-simulate -> tbv-ingest -> tbv-egoview. Skips when the
// executables are not built in this build tree (the egoview tests do not depend on them).
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "core/files.h"
#include "egoview/egoview_stage.h"
#include "formats/image_io.h"
#include "log/ingest_shard.h"
#include "map/local_map.h"
#include "perturb/perturb_options.h"
#include "test_support.h"

namespace tbv {
namespace {

namespace fs = std::filesystem;

double luminance(const cv::Vec3b& rgb) {
  return 0.299 * rgb[0] + 0.587 * rgb[1] + 0.114 * rgb[2];
}

/// The simulator's paint (configs/sim.yaml texture:): lines 0.15 m, doubles 0.12 m at +-0.15 m,
/// dashes 3 m on / 9 m off without our whole-piece stretch, so only solid lines are compared.
bool is_solid(LaneMarkType type) {
  for (const MarkStroke& s : mark_strokes(type, BoundarySide::Left))
    if (s.pattern != StrokePattern::Solid) return false;
  return is_painted(type);
}

bool is_paint_colour(const cv::Vec3b& p) {
  return (p == cv::Vec3b(255, 255, 255)) || (p == cv::Vec3b(250, 210, 1));
}

TEST(EgoViewE2E, SimulatedLogMarkingsLandOnPaintAndOutputsAreDeterministic) {
  const fs::path bin = testing::binary_dir() / "bin";
  for (const char* exe : {"tbv-simulate", "tbv-ingest", "tbv-egoview"})
    if (!fs::exists(bin / exe)) GTEST_SKIP() << exe << " is not built in " << bin;
  testing::ScratchDir dir;
  // The world's double-line geometry (the line width is the doubles' 0.12 m, inside both kinds).
  const std::string config = (testing::source_dir() / "configs/test.yaml").string() +
                             " --set egoview.double_line_offset_m=0.15 --set egoview.line_width_m=0.12";
  EgoViewOptions options;
  options.double_line_offset_m = 0.15;
  options.line_width_m = 0.12;
  const auto sim =
      testing::run_command(fmt::format("{} --out {} --duration 2 --threads 2 2>/dev/null",
                                       (bin / "tbv-simulate").string(), (dir / "logs").string()));
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const std::string log_id = testing::last_line(sim.output);
  const fs::path log_dir = dir / "logs" / log_id;
  for (const char* threads : {"1", "2"}) {
    const fs::path out = dir / (std::string("out") + threads);
    const auto ingest =
        testing::run_command(fmt::format("{} --config {} --out {} {} 2>&1", (bin / "tbv-ingest").string(),
                                         config, out.string(), log_dir.string()));
    ASSERT_EQ(ingest.exit_code, 0) << ingest.output;
    const auto ego = testing::run_command(fmt::format("{} --config {} --out {} --threads {} {} 2>&1",
                                                      (bin / "tbv-egoview").string(), config, out.string(),
                                                      threads, log_dir.string()));
    ASSERT_EQ(ego.exit_code, 0) << ego.output;
    std::istringstream lines(ego.output);
    for (std::string line; std::getline(lines, line);)
      if (line.find("ms per ego map") != std::string::npos) spdlog::info("threads {}: {}", threads, line);
  }
  const fs::path ego1 = dir / "out1" / log_id / "egoview", ego2 = dir / "out2" / log_id / "egoview";
  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(ego1)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  ASSERT_GT(names.size(), 4u);
  for (const std::string& name : names) EXPECT_EQ(read_file(ego1 / name), read_file(ego2 / name)) << name;

  // Painted markings within 30 m (LiDAR depth) that are drawn must fall on bright camera pixels.
  const IngestShard shard = load_ingest_shard(dir / "out1" / log_id / "ingest");
  const PinholeCamera camera = shard.camera("ring_front_center");
  const VectorMap vector_map = VectorMap::load_file(log_dir / shard.files.vector_map);
  const GroundRaster ground =
      GroundRaster::load(log_dir / shard.files.ground_height, log_dir / shard.files.sim2);
  const LocalMapOptions local_options = perturb_local_map_options(20.0, PerturbOptions{});
  long marking = 0, on_paint = 0;
  int frames = 0;
  for (const ShardFrame& frame : shard.frames) {
    const fs::path map_png = ego1 / fmt::format("{}.ego_map.png", frame.timestamp_ns);
    if (!fs::exists(map_png)) continue;
    ++frames;
    const cv::Mat map = image::read_image(map_png);
    const std::string jpeg = read_file(ego1 / fmt::format("{}.ego_sensor.jpg", frame.timestamp_ns));
    const cv::Mat sensor = image::decode_jpeg(jpeg, "sensor");
    ASSERT_EQ(map.size(), sensor.size());
    const EgoFrameInputs in = load_ego_frame(shard, frame, camera, log_dir);
    // Lane markings only: the same map without crosswalks (whose stripe phase is not the
    // simulator's), counted where the stage's positive shows the same paint colour.
    LocalMap lines =
        LocalMap::build(vector_map, in.city_SE3_ego_image.translation().head<2>(), local_options);
    lines.crossings.clear();
    for (LocalLane& lane : lines.lanes) {
      lane.render_left = lane.render_left && is_solid(lane.lane.left_mark);
      lane.render_right = lane.render_right && is_solid(lane.lane.right_mark);
    }
    const cv::Mat lines_only =
        EgoViewRenderer(options).render(lines, {camera, in.city_SE3_ego_image, &ground, &in.depth});
    // The road's brightness: the median luminance under the lane polygons.
    std::vector<double> road;
    for (int r = 0; r < map.rows; r += 4)
      for (int c = 0; c < map.cols; c += 4)
        if (map.at<cv::Vec3b>(r, c) == cv::Vec3b(168, 168, 168))
          road.push_back(luminance(sensor.at<cv::Vec3b>(r, c)));
    ASSERT_FALSE(road.empty());
    std::nth_element(road.begin(), road.begin() + road.size() / 2, road.end());
    const double threshold = 0.5 * (road[road.size() / 2] + 200.0);
    for (int r = 0; r < map.rows; ++r) {
      for (int c = 0; c < map.cols; ++c) {
        const cv::Vec3b& p = map.at<cv::Vec3b>(r, c);
        if (!is_paint_colour(p) || lines_only.at<cv::Vec3b>(r, c) != p) continue;
        const float d = in.depth.at(c, r);
        if (!(d <= 30.0f)) continue;
        ++marking;
        on_paint += luminance(sensor.at<cv::Vec3b>(r, c)) >= threshold ? 1 : 0;
      }
    }
    if (const char* overlay = std::getenv("TBV_EGOVIEW_OVERLAY")) {  // a debugging aid
      cv::Mat blend;
      cv::addWeighted(sensor, 0.6, map, 0.4, 0.0, blend);
      image::write_png(fs::path(overlay) / fmt::format("{}.overlay.png", frame.timestamp_ns), blend);
    }
    spdlog::info("frame {}: road median luminance {:.0f}, paint threshold {:.0f}", frame.timestamp_ns,
                 road[road.size() / 2], threshold);
  }
  ASSERT_GT(frames, 0);
  ASSERT_GT(marking, 1000);
  const double fraction = static_cast<double>(on_paint) / static_cast<double>(marking);
  spdlog::info("{} marking pixels within 30 m over {} frames, {:.1f}% on paint", marking, frames,
               100.0 * fraction);
  EXPECT_GT(fraction, 0.9);
}

TEST(EgoViewE2E, LabelsUnderBothVisibilityRules) {
  const fs::path bin = testing::binary_dir() / "bin";
  for (const char* exe : {"tbv-simulate", "tbv-ingest", "tbv-egoview"})
    if (!fs::exists(bin / exe)) GTEST_SKIP() << exe << " is not built in " << bin;
  testing::ScratchDir dir;
  const std::string config = (testing::source_dir() / "configs/test.yaml").string();
  const auto sim =
      testing::run_command(fmt::format("{} --out {} --duration 1 --threads 2 2>/dev/null",
                                       (bin / "tbv-simulate").string(), (dir / "logs").string()));
  ASSERT_EQ(sim.exit_code, 0) << sim.output;
  const std::string log_id = testing::last_line(sim.output);
  const fs::path log_dir = dir / "logs" / log_id, out = dir / "out";
  const auto ingest =
      testing::run_command(fmt::format("{} --config {} --out {} {} 2>&1", (bin / "tbv-ingest").string(),
                                       config, out.string(), log_dir.string()));
  ASSERT_EQ(ingest.exit_code, 0) << ingest.output;
  const IngestShard shard = load_ingest_shard(out / log_id / "ingest");
  ASSERT_FALSE(shard.frames.empty());
  const PinholeCamera camera = shard.camera("ring_front_center");
  const EgoFrameInputs first = load_ego_frame(shard, shard.frames.front(), camera, log_dir);
  ASSERT_TRUE(first.skip_reason.empty()) << first.skip_reason;
  // Two 2 m crosswalk events: 10 m in front of the first frame's camera and 10 m behind the car.
  const Eigen::Vector2d ego = first.city_SE3_ego_image.translation().head<2>();
  const Eigen::Vector2d forward = first.city_SE3_ego_image.rotation().col(0).head<2>().normalized();
  auto square = [](const Eigen::Vector2d& c) {
    nlohmann::json ring = nlohmann::json::array();
    for (const auto& d :
         {Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, -1), Eigen::Vector2d(1, 1), Eigen::Vector2d(-1, 1)})
      ring.push_back({c.x() + d.x(), c.y() + d.y()});
    return ring;
  };
  const Eigen::Vector2d ahead = ego + 10.0 * forward, behind = ego - 10.0 * forward;
  const nlohmann::json annotations =
      nlohmann::json::array({{{"log_id", log_id},
                              {"events",
                               {{{"supercategory", "crosswalk_change"},
                                 {"change_type", "insert_crosswalk"},
                                 {"polygon", square(ahead)},
                                 {"City Coords", {ahead.x(), ahead.y()}}},
                                {{"supercategory", "crosswalk_change"},
                                 {"change_type", "delete_crosswalk"},
                                 {"polygon", square(behind)},
                                 {"City Coords", {behind.x(), behind.y()}}}}}}});
  write_file_atomic(dir / "annotations.json", annotations.dump());
  const auto ego_run = testing::run_command(fmt::format(
      "{} --config {} --set labels.annotations={} --out {} {} 2>&1", (bin / "tbv-egoview").string(), config,
      (dir / "annotations.json").string(), out.string(), log_dir.string()));
  ASSERT_EQ(ego_run.exit_code, 0) << ego_run.output;
  const auto labels = nlohmann::json::parse(read_file(out / log_id / "egoview" / "labels.json"));
  ASSERT_EQ(labels.at("format"), "tbvgen.egoview_labels/2");
  const auto& frame = labels.at("frames").at(0);
  EXPECT_EQ(frame.at("timestamp_ns").get<std::int64_t>(), shard.frames.front().timestamp_ns);
  for (const char* rule : {"reference", "occlusion_aware"}) {
    const auto& events = frame.at(rule).at("events");
    EXPECT_TRUE(events.at(0).at("visible").get<bool>()) << rule;
    EXPECT_FALSE(events.at(1).at("visible").get<bool>()) << rule;
    EXPECT_FALSE(frame.at(rule).at("is_match_paper").get<bool>()) << rule;
    EXPECT_EQ(frame.at(rule).at("class_name_paper"), "delete_crosswalk")
        << rule;  // world insert = map delete
  }
}

}  // namespace
}  // namespace tbv
