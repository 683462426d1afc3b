// Calibration, poses and sweeps read from the real sample logs (docs/log-format.md §2.8, §3.4).
#include "log/calibration.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "test_support.h"

namespace tbv {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

Calibration sample_calibration(const std::filesystem::path& log) {
  return read_calibration(log / "calibration/egovehicle_SE3_sensor.feather",
                          log / "calibration/intrinsics.feather");
}

TEST(Calibration, ReadsTheRealSampleByColumnName) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Calibration cal = sample_calibration(data / "av2_sensor" / testing::kSampleLogId);
  ASSERT_EQ(cal.cameras.size(), 9u);
  ASSERT_EQ(cal.lidars.size(), 2u);
  EXPECT_EQ(cal.lidars[0].name, "down_lidar");
  EXPECT_EQ(cal.lidars[1].name, "up_lidar");
  const QuatPose& up = cal.lidars[1].ego_SE3_sensor;
  EXPECT_NEAR(up.qw, 0.9999870714742982, 1e-15);
  EXPECT_NEAR(up.qz, -0.005084966495157445, 1e-15);
  EXPECT_NEAR(up.tx, 1.35018, 1e-5);
  EXPECT_NEAR(up.tz, 1.64042, 1e-5);
  const CameraCalibration* fc = cal.find_camera("ring_front_center");
  ASSERT_NE(fc, nullptr);
  EXPECT_EQ(fc->width, 1550);
  EXPECT_EQ(fc->height, 2048);
  EXPECT_DOUBLE_EQ(fc->fx, 1776.0414843455);
  EXPECT_DOUBLE_EQ(fc->fy, 1776.0414843455);
  EXPECT_DOUBLE_EQ(fc->cx, 777.9905731522801);
  EXPECT_DOUBLE_EQ(fc->cy, 1013.5243245107571);
  EXPECT_DOUBLE_EQ(fc->k1, -0.24073199487285743);
  EXPECT_EQ(cal.find_camera("up_lidar"), nullptr);
}

TEST(Calibration, YawAndFovTableOfTheSampleLog) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Calibration cal = sample_calibration(data / "av2_sensor" / testing::kSampleLogId);
  struct Row {
    const char* name;
    int w, h;
    double yaw, hfov, vfov;
  };
  const Row table[] = {
      {"ring_front_center", 1550, 2048, 0.0, 47.1, 59.9},  {"ring_front_left", 2048, 1550, 44.9, 62.5, 49.3},
      {"ring_front_right", 2048, 1550, -45.0, 62.5, 49.4}, {"ring_side_left", 2048, 1550, 99.2, 62.5, 49.3},
      {"ring_side_right", 2048, 1550, -98.9, 62.5, 49.4},  {"ring_rear_left", 2048, 1550, 153.1, 62.6, 49.4},
      {"ring_rear_right", 2048, 1550, -152.8, 62.4, 49.3}, {"stereo_front_left", 2048, 1550, 0.0, 62.4, 49.3},
      {"stereo_front_right", 2048, 1550, 0.3, 62.4, 49.3}};
  for (const Row& row : table) {
    const CameraCalibration* c = cal.find_camera(row.name);
    ASSERT_NE(c, nullptr) << row.name;
    const PinholeCamera cam = c->camera();
    EXPECT_EQ(cam.width(), row.w) << row.name;
    EXPECT_EQ(cam.height(), row.h) << row.name;
    EXPECT_NEAR(cam.yaw() * kDeg, row.yaw, 0.1) << row.name;
    EXPECT_NEAR(cam.horizontal_fov() * kDeg, row.hfov, 0.1) << row.name;
    EXPECT_NEAR(cam.vertical_fov() * kDeg, row.vfov, 0.1) << row.name;
  }
}

TEST(Calibration, RealCamerasProjectAndUnprojectSubPixel) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Calibration cal = sample_calibration(data / "av2_sensor" / testing::kSampleLogId);
  for (const auto& c : cal.cameras) {
    const PinholeCamera cam = c.camera();
    // On the optical axis, 12 m out: lands on (cx, cy).
    const Eigen::Vector3d axis = cam.ego_SE3_camera().rotation().col(2);
    const ImagePoint centre = cam.project_ego(cam.ego_SE3_camera().translation() + 12.0 * axis);
    EXPECT_NEAR(centre.u, c.cx, 1e-9) << c.name;
    EXPECT_NEAR(centre.v, c.cy, 1e-9) << c.name;
    EXPECT_NEAR(centre.z, 12.0, 1e-9) << c.name;
    for (const auto& [col, row] :
         {std::pair{0, 0}, {c.width - 1, c.height - 1}, {c.width / 3, c.height / 5}}) {
      const Eigen::Vector3d p = cam.ego_SE3_camera().translation() + 20.0 * cam.pixel_ray_ego(col, row);
      const ImagePoint back = cam.project_ego(p);
      EXPECT_NEAR(back.u, col, 1e-6) << c.name;
      EXPECT_NEAR(back.v, row, 1e-6) << c.name;
    }
  }
}

TEST(Calibration, OtherVehiclesDiffer) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const Calibration cal = sample_calibration(data / "av2_sensor" / "test_log");
  ASSERT_NE(cal.find_camera("ring_front_center"), nullptr);
  EXPECT_NEAR(cal.find_camera("ring_front_center")->fx, 1683.46, 0.01);
  EXPECT_NEAR(cal.find_camera("ring_front_center")->camera().horizontal_fov() * kDeg, 49.4, 0.1);
}

TEST(Calibration, MissingIntrinsicsFileIsAnErrorNamingIt) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const auto dummy = data / "av2_sensor" / "dummy";
  try {
    sample_calibration(dummy);
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("intrinsics.feather"), std::string::npos) << e.what();
  }
}

TEST(Poses, RealPoseTable) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const PoseTable poses =
      read_pose_table(data / "av2_sensor" / testing::kSampleLogId / "city_SE3_egovehicle.feather");
  ASSERT_EQ(poses.size(), 2706u);
  EXPECT_EQ(poses.timestamps().front(), 315966253572412942);
  EXPECT_EQ(poses.timestamps().back(), 315966269522412935);
  const auto row0 = poses.exact(315966253572412942);
  ASSERT_TRUE(row0.has_value());
  EXPECT_DOUBLE_EQ(row0->translation().x(), 5172.668216028519);
  EXPECT_DOUBLE_EQ(row0->translation().y(), 2419.102799750701);
  EXPECT_DOUBLE_EQ(row0->translation().z(), 66.92979846582436);
  // Both sweep timestamps have exact poses (rows 1983 and 2000).
  EXPECT_EQ(poses.timestamps()[1983], 315966265259836000);
  EXPECT_EQ(poses.timestamps()[2000], 315966265360032000);
  EXPECT_TRUE(poses.exact(315966265259836000).has_value());
  // 1 ns off is not an exact match, but interpolates within a 10 ms gap.
  EXPECT_FALSE(poses.exact(315966265259836001).has_value());
  const auto near = poses.lookup(315966265259836001, 10'000'000);
  ASSERT_TRUE(near.has_value());
  EXPECT_TRUE(near->interpolated);
  EXPECT_LT((near->pose.translation() - poses.exact(315966265259836000)->translation()).norm(), 1e-3);
}

TEST(Sweeps, RealSweepRowZero) {
  TBV_REQUIRE_SAMPLE_DATA(data);
  const LidarSweep sweep = read_lidar_sweep(data / "av2_sensor" / testing::kSampleLogId /
                                            "sensors/lidar/315966265259836000.feather");
  ASSERT_EQ(sweep.size(), 99229u);
  EXPECT_FLOAT_EQ(sweep.x[0], -1.537109375f);
  EXPECT_FLOAT_EQ(sweep.y[0], 3.060546875f);
  EXPECT_FLOAT_EQ(sweep.z[0], -0.322509765625f);
  ASSERT_EQ(sweep.intensity.size(), 99229u);
  EXPECT_EQ(sweep.intensity[0], 10);
  EXPECT_EQ(read_lidar_sweep(data / "av2_sensor/dummy/sensors/lidar/315968663259918000.feather").size(), 2u);
}

}  // namespace
}  // namespace tbv
