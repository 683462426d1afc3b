// PinholeCamera on synthetic calibrations with known answers (the real-calibration checks of
// docs/log-format.md §3.4 live in tests/unit/log/calibration_test.cpp, which can read Feather).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "geometry/pinhole_camera.h"

namespace tbv {
namespace {

constexpr double kDeg = 180.0 / std::numbers::pi;

// A camera looking along ego +x rotated by `yaw` about ego z: camera x = right, y = down, z = forward.
SE3 camera_pose(double yaw, const Eigen::Vector3d& t) {
  Eigen::Matrix3d forward;  // columns: camera axes in ego coordinates for yaw 0
  forward << 0, 0, 1,       //
      -1, 0, 0,             //
      0, -1, 0;
  return SE3(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * forward, t);
}

PinholeCamera front_center() {
  return PinholeCamera("ring_front_center", 1550, 2048, 1776.0414843455, 1776.0414843455, 777.9905731522801,
                       1013.5243245107571, camera_pose(0.0, {1.6, 0.0, 1.4}), {-0.24073199487285743, 0, 0});
}

TEST(PinholeCamera, PointOnOpticalAxisLandsOnPrincipalPoint) {
  const PinholeCamera cam = front_center();
  const ImagePoint p = cam.project_ego(Eigen::Vector3d(11.6, 0.0, 1.4));  // 10 m ahead of the camera
  EXPECT_NEAR(p.u, 777.9905731522801, 1e-9);
  EXPECT_NEAR(p.v, 1013.5243245107571, 1e-9);
  EXPECT_NEAR(p.z, 10.0, 1e-12);
  EXPECT_TRUE(cam.is_valid(p));
}

TEST(PinholeCamera, LeftOfTheCarIsLeftInTheImage) {
  const PinholeCamera cam = front_center();
  // 1 m to the left (ego +y) at 10 m: u = cx - fx * 0.1.
  const ImagePoint p = cam.project_ego(Eigen::Vector3d(11.6, 1.0, 1.4));
  EXPECT_NEAR(p.u, 777.9905731522801 - 177.60414843455, 1e-9);
  // 1 m up is up in the image (smaller row).
  EXPECT_LT(cam.project_ego(Eigen::Vector3d(11.6, 0.0, 2.4)).v, 1013.0);
}

TEST(PinholeCamera, PixelRayRoundTripIsSubPixel) {
  const PinholeCamera cam("c", 2048, 1550, 1688.5, 1688.5, 1021.2, 771.9, camera_pose(0.3, {1.0, 0.5, 1.5}));
  for (const auto& [col, row] : {std::pair{0, 0}, {2047, 1549}, {1021, 772}, {13, 1200}}) {
    const Eigen::Vector3d ego_dir = cam.pixel_ray_ego(col, row);
    const Eigen::Vector3d point = cam.ego_SE3_camera().translation() + 7.25 * ego_dir;
    const ImagePoint p = cam.project_ego(point);
    EXPECT_NEAR(p.u, col, 1e-9);
    EXPECT_NEAR(p.v, row, 1e-9);
    const auto pixel = cam.pixel_containing(p);
    ASSERT_TRUE(pixel.has_value());
    EXPECT_EQ(*pixel, (PixelIndex{col, row}));
  }
}

TEST(PinholeCamera, ValidityExcludesLastColumnAndRowAndPointsBehind) {
  const PinholeCamera cam("c", 100, 50, 80, 80, 49.5, 24.5, SE3());
  EXPECT_TRUE(cam.is_valid({0.0, 0.0, 1.0}));
  EXPECT_TRUE(cam.is_valid({98.999, 48.999, 1.0}));
  EXPECT_FALSE(cam.is_valid({99.0, 10.0, 1.0}));  // last column excluded (av2 rule)
  EXPECT_FALSE(cam.is_valid({10.0, 49.0, 1.0}));  // last row excluded
  EXPECT_FALSE(cam.is_valid({-0.001, 10.0, 1.0}));
  EXPECT_FALSE(cam.is_valid({10.0, 10.0, -1.0}));  // behind the camera
  EXPECT_FALSE(cam.is_valid({10.0, 10.0, 0.0}));
  // Without the exclusion: every point whose pixel exists.
  EXPECT_TRUE(cam.is_inside_image({99.0, 49.0, 1.0}));
  EXPECT_TRUE(cam.is_inside_image({-0.5, -0.5, 1.0}));
  EXPECT_FALSE(cam.is_inside_image({99.5, 10.0, 1.0}));
  EXPECT_EQ(cam.pixel_containing({10.49, 3.5, 1.0}), (PixelIndex{10, 4}));
  EXPECT_FALSE(cam.pixel_containing({10.0, 10.0, -2.0}).has_value());
}

TEST(PinholeCamera, YawAndFieldOfView) {
  const PinholeCamera fc = front_center();
  EXPECT_NEAR(fc.yaw() * kDeg, 0.0, 1e-9);
  EXPECT_NEAR(fc.horizontal_fov() * kDeg, 47.1, 0.05);
  EXPECT_NEAR(fc.vertical_fov() * kDeg, 59.9, 0.05);
  const PinholeCamera left("l", 2048, 1550, 1688.0, 1688.0, 1024, 775, camera_pose(99.2 / kDeg, {1, 1, 1.5}));
  EXPECT_NEAR(left.yaw() * kDeg, 99.2, 1e-9);
  EXPECT_NEAR(left.horizontal_fov() * kDeg, 2.0 * std::atan(2048.0 / 3376.0) * kDeg, 1e-12);
}

TEST(PinholeCamera, HalfResolutionKeepsPixelCentresConsistent) {
  const PinholeCamera full("ring_rear_left", 2048, 1550, 1686.0, 1686.0, 1030.3, 770.7,
                           camera_pose(2.67, {0, 0.9, 1.5}));
  const PinholeCamera half = full.scaled(0.5);
  EXPECT_EQ(half.width(), 1024);
  EXPECT_EQ(half.height(), 775);
  EXPECT_DOUBLE_EQ(half.fx(), 843.0);
  EXPECT_DOUBLE_EQ(half.cx(), (1030.3 + 0.5) * 0.5 - 0.5);
  EXPECT_DOUBLE_EQ(half.cy(), (770.7 + 0.5) * 0.5 - 0.5);
  // Half-resolution pixel (i, j) is the 2x2 block of full pixels 2i..2i+1, 2j..2j+1, whose centre
  // is (2i + 0.5, 2j + 0.5) in full-resolution K coordinates: both rays must agree.
  for (const auto& [i, j] : {std::pair{0, 0}, {511, 387}, {1023, 774}}) {
    const Eigen::Vector3d a = half.pixel_ray(i, j);
    const Eigen::Vector3d b = full.ray_camera(2 * i + 0.5, 2 * j + 0.5);
    EXPECT_LT((a - b).norm(), 1e-12) << i << "," << j;
  }
  EXPECT_NEAR(half.horizontal_fov(), full.horizontal_fov(), 1e-12);
  EXPECT_EQ(half.distortion(), full.distortion());
}

TEST(PinholeCamera, RejectsBadIntrinsics) {
  EXPECT_THROW(PinholeCamera("c", 0, 10, 1, 1, 0, 0, SE3()), Error);
  EXPECT_THROW(PinholeCamera("c", 10, 10, -1, 1, 0, 0, SE3()), Error);
  EXPECT_THROW(PinholeCamera("c", 10, 10, 1, 1, std::nan(""), 0, SE3()), Error);
}

}  // namespace
}  // namespace tbv
