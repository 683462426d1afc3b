// End-to-end checks of written simulated logs: layout, re-reading with the project's own
// readers, the camera/extrinsics/pose conventions (painted map features project onto paint),
// determinism across thread counts, world changes and real-log mode.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <tbb/global_control.h>

#include <cmath>
#include <map>
#include <set>

#include "core/files.h"
#include "formats/feather.h"
#include "formats/image_io.h"
#include "formats/npy.h"
#include "map/ground_raster.h"
#include "map/vector_map.h"
#include "sim/camera_simulator.h"
#include "sim/log_simulator.h"
#include "sim/sensor_rig.h"
#include "test_support.h"

namespace tbv::sim {
namespace {

namespace fs = std::filesystem;
using tbv::testing::ScratchDir;

SimOptions small_options(const fs::path& out, double duration) {
  SimOptions o;
  o.out_root = out;
  o.seed = 42;
  o.duration_s = duration;
  o.lidar.azimuth_step_deg = 4.0;
  o.scene_radius_m = 90.0;
  o.orthophoto_m_per_px = 0.1;
  return o;
}

std::set<std::string> names_in(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

std::map<std::string, std::string> all_files(const fs::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) out[fs::relative(e.path(), root).string()] = read_file(e.path());
  return out;
}

struct ReadBack {
  std::map<std::int64_t, SE3> poses;
  std::map<std::string, SimCamera> cameras;
};

/// The log's poses and calibration through the project's own Feather reader.
ReadBack read_back(const fs::path& log) {
  ReadBack rb;
  const auto p = feather::Table::read_file(log / "city_SE3_egovehicle.feather");
  const auto ts = p.values<std::int64_t>("timestamp_ns");
  for (std::size_t i = 0; i < ts.size(); ++i)
    rb.poses[ts[i]] =
        SE3::from_quaternion(p.values<double>("qw")[i], p.values<double>("qx")[i], p.values<double>("qy")[i],
                             p.values<double>("qz")[i], p.values<double>("tx_m")[i],
                             p.values<double>("ty_m")[i], p.values<double>("tz_m")[i]);
  const auto intr = feather::Table::read_file(log / "calibration" / "intrinsics.feather");
  const auto extr = feather::Table::read_file(log / "calibration" / "egovehicle_SE3_sensor.feather");
  const auto names = intr.strings("sensor_name");
  const auto enames = extr.strings("sensor_name");
  for (std::size_t i = 0; i < names.size(); ++i) {
    SimCamera c;
    c.name = names[i];
    c.fx = intr.values<double>("fx_px")[i];
    c.fy = intr.values<double>("fy_px")[i];
    c.cx = intr.values<double>("cx_px")[i];
    c.cy = intr.values<double>("cy_px")[i];
    c.width = intr.values<std::uint16_t>("width_px")[i];
    c.height = intr.values<std::uint16_t>("height_px")[i];
    const std::size_t j =
        static_cast<std::size_t>(std::find(enames.begin(), enames.end(), c.name) - enames.begin());
    c.ego_SE3_cam = SE3::from_quaternion(extr.values<double>("qw")[j], extr.values<double>("qx")[j],
                                         extr.values<double>("qy")[j], extr.values<double>("qz")[j],
                                         extr.values<double>("tx_m")[j], extr.values<double>("ty_m")[j],
                                         extr.values<double>("tz_m")[j]);
    rb.cameras[c.name] = c;
  }
  return rb;
}

std::vector<std::int64_t> stamps(const fs::path& dir) {
  std::vector<std::int64_t> out;
  for (const auto& e : fs::directory_iterator(dir)) out.push_back(std::stoll(e.path().stem().string()));
  std::sort(out.begin(), out.end());
  return out;
}

class SmallLog : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir();
    result_ = new SimResult(simulate_log(small_options(dir_->path(), 0.25)));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete dir_;
  }
  static ScratchDir* dir_;
  static SimResult* result_;
};
ScratchDir* SmallLog::dir_ = nullptr;
SimResult* SmallLog::result_ = nullptr;

TEST_F(SmallLog, HasExactlyTheTbvLayout) {
  const fs::path log = result_->log_dir;
  EXPECT_EQ(result_->log_id.size(), 32u + 10u);
  EXPECT_TRUE(result_->log_id.ends_with("__Sim_2026"));
  EXPECT_EQ(names_in(log),
            (std::set<std::string>{"calibration", "city_SE3_egovehicle.feather", "map", "sensors"}));
  EXPECT_EQ(names_in(log / "sensors"), (std::set<std::string>{"cameras", "lidar"}));
  EXPECT_EQ(names_in(log / "calibration"),
            (std::set<std::string>{"egovehicle_SE3_sensor.feather", "intrinsics.feather"}));
  const std::string id = result_->log_id;
  EXPECT_EQ(names_in(log / "map"),
            (std::set<std::string>{"log_map_archive_" + id + "____PIT_city_00000.json",
                                   id + "_ground_height_surface____PIT.npy", id + "___img_Sim2_city.json"}));
  const auto cams = names_in(log / "sensors" / "cameras");
  EXPECT_EQ(cams, std::set<std::string>(tbv_camera_order().begin(), tbv_camera_order().end()));
  EXPECT_TRUE(fs::exists(result_->truth_dir / "truth.json"));
  EXPECT_TRUE(fs::exists(result_->truth_dir / "annotations.json"));
}

TEST_F(SmallLog, ReadsBackThroughTheProjectReaders) {
  const fs::path log = result_->log_dir;
  const auto poses = feather::Table::read_file(log / "city_SE3_egovehicle.feather");
  const auto ts = poses.values<std::int64_t>("timestamp_ns");
  ASSERT_GT(ts.size(), 30u);
  for (std::size_t i = 1; i < ts.size(); ++i) EXPECT_LT(ts[i - 1], ts[i]);
  EXPECT_EQ(std::to_string(ts[0]).size(), 18u);
  const std::set<std::int64_t> pose_ts(ts.begin(), ts.end());
  const auto sweeps = stamps(log / "sensors" / "lidar");
  ASSERT_EQ(sweeps.size(), 3u);
  for (auto t : sweeps) {
    EXPECT_EQ(t % 1000, 0);
    EXPECT_TRUE(pose_ts.count(t));
  }
  for (const auto& cam : tbv_camera_order()) {
    const auto imgs = stamps(log / "sensors" / "cameras" / cam);
    EXPECT_EQ(imgs.size(), 5u) << cam;
    for (auto t : imgs) EXPECT_TRUE(pose_ts.count(t));
  }
  // Intrinsics: TbV column order (height before width), 7 rows, principal point off-centre.
  const auto intr = feather::Table::read_file(log / "calibration" / "intrinsics.feather");
  ASSERT_EQ(intr.num_rows(), 7u);
  EXPECT_EQ(intr.columns()[8].name(), "height_px");
  EXPECT_EQ(intr.columns()[9].name(), "width_px");
  EXPECT_EQ(intr.strings("sensor_name")[0], "ring_front_center");
  EXPECT_EQ(intr.values<std::uint16_t>("height_px")[0], 2048);
  EXPECT_EQ(intr.values<std::uint16_t>("width_px")[0], 1550);
  EXPECT_DOUBLE_EQ(intr.values<double>("cx_px")[0], procedural_rig().cameras[0].cx);
  EXPECT_EQ(feather::Table::read_file(log / "calibration" / "egovehicle_SE3_sensor.feather").num_rows(), 9u);
  // LiDAR: TbV columns only, float16 coordinates.
  const auto sweep =
      feather::Table::read_file(log / "sensors" / "lidar" / (std::to_string(sweeps[0]) + ".feather"));
  EXPECT_EQ(sweep.column("x").type(), feather::Type::Float16);
  EXPECT_EQ(sweep.column("intensity").type(), feather::Type::UInt8);
  EXPECT_EQ(sweep.column("laser_number").type(), feather::Type::UInt8);
  EXPECT_FALSE(sweep.has_column("offset_ns"));
  EXPECT_GT(sweep.num_rows(), 1000u);
  for (auto l : sweep.values<std::uint8_t>("laser_number")) EXPECT_LT(l, 64);
  // Map and ground raster: the pose sits 0.33 m above the raster, truncation lookup.
  const std::string id = result_->log_id;
  const VectorMap map =
      VectorMap::load_file(log / "map" / ("log_map_archive_" + id + "____PIT_city_00000.json"));
  EXPECT_GT(map.lane_segments.size(), 60u);
  EXPECT_EQ(map.pedestrian_crossings.size(), 4u);
  const auto arr = npy::read_file(log / "map" / (id + "_ground_height_surface____PIT.npy"));
  EXPECT_EQ(arr.stored_dtype, npy::DType::Float16);
  const GroundRaster raster = GroundRaster::load(log / "map" / (id + "_ground_height_surface____PIT.npy"),
                                                 log / "map" / (id + "___img_Sim2_city.json"));
  EXPECT_NEAR(raster.city_to_raster().scale(), 10.0 / 3.0, 1e-12);
  const auto tx = poses.values<double>("tx_m"), ty = poses.values<double>("ty_m"),
             tz = poses.values<double>("tz_m");
  for (std::size_t i = 0; i < ts.size(); i += 10)
    EXPECT_NEAR(tz[i] - raster.height_at(tx[i], ty[i]), 0.33, 0.06);
  // JPEG sizes.
  const auto front = stamps(log / "sensors" / "cameras" / "ring_front_center");
  const cv::Mat img = image::read_jpeg(log / "sensors" / "cameras" / "ring_front_center" /
                                       (std::to_string(front[0]) + ".jpg"));
  EXPECT_EQ(img.cols, 1550);
  EXPECT_EQ(img.rows, 2048);
}

TEST_F(SmallLog, PaintedMapFeaturesProjectOntoPaintInTheImages) {
  const fs::path log = result_->log_dir;
  const ReadBack rb = read_back(log);
  const VectorMap map =
      VectorMap::load_file(log / "map" / ("log_map_archive_" + result_->log_id + "____PIT_city_00000.json"));
  const TextureParams tp;
  const std::string id = result_->log_id;
  const GroundRaster raster = GroundRaster::load(log / "map" / (id + "_ground_height_surface____PIT.npy"),
                                                 log / "map" / (id + "___img_Sim2_city.json"));
  auto on_ground = [&](const Eigen::Vector2d& q) {
    return Eigen::Vector3d(q.x(), q.y(), raster.height_bilinear(q.x(), q.y()));
  };
  // Paint: crosswalk bar centres and dash centres. Asphalt: dash-gap centres.
  // Each sample point carries the radius (m) around it that is known to be paint / asphalt.
  std::vector<std::pair<Eigen::Vector3d, double>> paint_pts, asphalt_pts;
  for (const auto& pc : map.pedestrian_crossings)
    for (const auto& bar : crosswalk_bars(pc.edge1[0].head<2>(), pc.edge1[1].head<2>(), pc.edge2[0].head<2>(),
                                          pc.edge2[1].head<2>(), tp, "")) {
      const Eigen::Vector2d c = (bar.ring[0] + bar.ring[1] + bar.ring[2] + bar.ring[3]) / 4;
      paint_pts.emplace_back(on_ground(c), 0.2);
    }
  for (const auto& lane : map.lane_segments) {
    if (lane.right_mark != LaneMarkType::DashedWhite) continue;
    const Polyline2 xy = to_xy(lane.right_boundary);
    for (double s = 0; s + 12 <= polyline_length(xy); s += 12) {
      const Eigen::Vector2d d = point_at_arc_length(xy, s + 1.5), g = point_at_arc_length(xy, s + 7.5);
      paint_pts.emplace_back(on_ground(d), 0.06);
      asphalt_pts.emplace_back(on_ground(g), 1.0);
    }
  }
  int paint_ok = 0, paint_n = 0, asphalt_ok = 0, asphalt_n = 0;
  std::string misses;
  for (const auto& [name, cam] : rb.cameras) {
    const auto imgs = stamps(log / "sensors" / "cameras" / name);
    const std::int64_t t = imgs[imgs.size() / 2];
    const cv::Mat img = image::read_jpeg(log / "sensors" / "cameras" / name / (std::to_string(t) + ".jpg"));
    cv::Mat body = cv::Mat::zeros(img.rows, img.cols, CV_8U);
    if (auto poly = ego_body_polygon(cam); !poly.empty())
      cv::fillPoly(body, std::vector<std::vector<cv::Point>>{poly}, 255);
    const SE3 ego_SE3_city = rb.poses.at(t).inverse();
    auto sample = [&](const std::pair<Eigen::Vector3d, double>& feature, double& mean) {
      const auto& [p, radius] = feature;
      const Eigen::Vector3d pe = ego_SE3_city * p;
      if (pe.head<2>().norm() > 30.0) return false;
      double u, v;
      if (!cam.project_ego(pe, u, v) || u < 4 || v < 4 || u > cam.width - 5 || v > cam.height - 5)
        return false;
      // Only where the known-colour disc covers the 3x3 window with a 1 px JPEG margin.
      for (int k = 0; k < 16; ++k) {
        const double a = k * M_PI / 8;
        double ur, vr;
        if (!cam.project_ego(ego_SE3_city * (p + radius * Eigen::Vector3d(std::cos(a), std::sin(a), 0)), ur,
                             vr) ||
            std::hypot(ur - u, vr - v) < 2.5)
          return false;
      }
      if (body.at<std::uint8_t>(static_cast<int>(v), static_cast<int>(u))) return false;
      const cv::Scalar m = cv::mean(img(cv::Rect(static_cast<int>(u) - 1, static_cast<int>(v) - 1, 3, 3)));
      mean = (m[0] + m[1] + m[2]) / 3;
      return true;
    };
    double m;
    for (const auto& p : paint_pts)
      if (sample(p, m)) {
        ++paint_n;
        paint_ok += m > 170;
        if (m <= 170)
          misses += fmt::format(" paint {} ({:.2f},{:.2f}) mean {:.0f};", name, p.first.x(), p.first.y(), m);
      }
    for (const auto& p : asphalt_pts)
      if (sample(p, m)) {
        ++asphalt_n;
        asphalt_ok += m < 120;
        if (m >= 120)
          misses +=
              fmt::format(" asphalt {} ({:.2f},{:.2f}) mean {:.0f};", name, p.first.x(), p.first.y(), m);
      }
  }
  EXPECT_GE(paint_n, 15);
  EXPECT_GE(asphalt_n, 3);
  EXPECT_GE(paint_ok, paint_n * 9 / 10) << paint_ok << " of " << paint_n << misses;
  EXPECT_GE(asphalt_ok, asphalt_n * 9 / 10) << asphalt_ok << " of " << asphalt_n << misses;
}

TEST_F(SmallLog, TruthRebuildsTheWorldTexture) {
  const auto truth = nlohmann::json::parse(read_file(result_->truth_dir / "truth.json"));
  EXPECT_EQ(truth.at("log_id"), result_->log_id);
  EXPECT_EQ(truth.at("cameras").size(), 7u);
  EXPECT_FALSE(truth.at("boxes").empty());
  const WorldTexture tex = WorldTexture::from_json(truth.at("world_texture"));
  const AnalyticGround ground(truth.at("ground").get<AnalyticGroundParams>());
  // The stop line of the east arm's inbound side, and the ground under a pose.
  EXPECT_GT(tex.color_at(1200 + 6.9 + 4.5, 2203.0).minCoeff(), 220);
  const ReadBack rb = read_back(result_->log_dir);
  const auto& [t0, pose] = *rb.poses.begin();
  EXPECT_NEAR(pose.translation().z() - ground.height(pose.translation().x(), pose.translation().y()), 0.33,
              1e-9);
  const cv::Mat ortho = image::read_image(result_->truth_dir / "orthophoto.png");
  EXPECT_EQ(ortho.cols, truth.at("orthophoto").at("width_px").get<int>());
}

TEST(SimLog, ByteIdenticalForAnyThreadCount) {
  ScratchDir a, b;
  SimResult ra, rb;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    ra = simulate_log(small_options(a.path(), 0.12));
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    rb = simulate_log(small_options(b.path(), 0.12));
  }
  EXPECT_EQ(ra.log_id, rb.log_id);
  const auto fa = all_files(a.path()), fb = all_files(b.path());
  ASSERT_EQ(fa.size(), fb.size());
  EXPECT_GT(fa.size(), 20u);
  for (const auto& [name, bytes] : fa) {
    ASSERT_TRUE(fb.count(name)) << name;
    EXPECT_TRUE(fb.at(name) == bytes) << name;
  }
}

TEST(SimLog, ChangesEditTheWorldButNotTheMap) {
  ScratchDir dir;
  SimOptions o = small_options(dir.path(), 0.12);
  o.changes = "delete_crosswalk:1,insert_crosswalk:1,repaint:1";
  o.write_cameras = false;
  const SimResult r = simulate_log(o);
  const auto ann = nlohmann::json::parse(read_file(r.truth_dir / "annotations.json"));
  ASSERT_EQ(ann.size(), 1u);
  EXPECT_EQ(ann[0].at("log_id"), r.log_id);
  const auto& events = ann[0].at("events");
  ASSERT_EQ(events.size(), 3u);
  const auto truth = nlohmann::json::parse(read_file(r.truth_dir / "truth.json"));
  const WorldTexture tex = WorldTexture::from_json(truth.at("world_texture"));
  const VectorMap map =
      VectorMap::load_file(r.log_dir / "map" / ("log_map_archive_" + r.log_id + "____PIT_city_00000.json"));
  EXPECT_EQ(map.pedestrian_crossings.size(), 4u);  // the map is unchanged (stale)
  int deleted = 0, inserted = 0, repainted = 0;
  for (const auto& e : events) {
    const std::string type = e.at("change_type");
    if (type == "delete_crosswalk" || type == "insert_crosswalk") {
      EXPECT_EQ(e.at("supercategory"), "crosswalk_change");
      ASSERT_EQ(e.at("polygon").size(), 4u);
      double white = 0;
      Eigen::Vector2d c = Eigen::Vector2d::Zero();
      for (const auto& v : e.at("polygon")) c += Eigen::Vector2d(v[0].get<double>(), v[1].get<double>()) / 4;
      for (int i = -10; i <= 10; ++i) white += tex.paint_coverage(c.x() + 0.1 * i, c.y() + 0.13 * i) > 0.5;
      if (type == "delete_crosswalk") {
        ++deleted;
        EXPECT_EQ(white, 0);
      } else {
        ++inserted;
        EXPECT_GT(white, 4);
      }
    } else {
      ++repainted;
      EXPECT_EQ(e.at("previous_type"), "DASHED_WHITE");
      EXPECT_EQ(e.at("new_type"), "SOLID_WHITE");
      const auto& ends = e.at("change_endpoints");
      const Eigen::Vector2d a(ends[0].at("City Coords")[0].get<double>(),
                              ends[0].at("City Coords")[1].get<double>());
      const Eigen::Vector2d b(ends[1].at("City Coords")[0].get<double>(),
                              ends[1].at("City Coords")[1].get<double>());
      const Eigen::Vector2d gap = a + (b - a).normalized() * 7.5;  // was a dash gap
      EXPECT_GT(tex.paint_coverage(gap.x(), gap.y()), 0.9);
    }
  }
  EXPECT_EQ(deleted, 1);
  EXPECT_EQ(inserted, 1);
  EXPECT_EQ(repainted, 1);
}

TEST(SimLog, RealLogModeUsesTheRealRigAtTbvResolution) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  ScratchDir dir;
  SimOptions o = small_options(dir.path(), 0.12);
  o.from_log = data / "av2_sensor" / tbv::testing::kSampleLogId;
  const SimResult r = simulate_log(o);
  const ReadBack rb = read_back(r.log_dir);
  ASSERT_EQ(rb.cameras.size(), 7u);
  EXPECT_EQ(rb.cameras.at("ring_front_center").width, 1550);
  EXPECT_NEAR(rb.cameras.at("ring_front_center").fx, 1776.0414843455, 1e-9);
  EXPECT_EQ(rb.cameras.at("ring_rear_left").width, 1024);
  EXPECT_EQ(rb.cameras.at("ring_rear_left").height, 775);
  for (const auto& cam : tbv_camera_order())
    EXPECT_FALSE(stamps(r.log_dir / "sensors" / "cameras" / cam).empty());
  // Poses follow the real log (first real pose: x = 5172.67).
  EXPECT_NEAR(rb.poses.begin()->second.translation().x(), 5172.67, 0.5);
  EXPECT_EQ(stamps(r.log_dir / "sensors" / "lidar").size(), 2u);
}

}  // namespace
}  // namespace tbv::sim
