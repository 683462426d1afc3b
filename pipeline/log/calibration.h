#pragma once
// Reading the raw tables of a log by column name (docs/log-format.md §2.2-2.5): calibration
// (egovehicle_SE3_sensor + intrinsics), the ego poses, and LiDAR sweeps. Every error is a
// tbv::Error naming the file and the problem (missing column, wrong type, bad row).
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/pinhole_camera.h"
#include "geometry/pose_interpolation.h"
#include "geometry/se3.h"

namespace tbv {

/// An SE(3) in the AV2 column layout: unit quaternion scalar first (as in the file, sign kept),
/// translation in metres. Values round-trip exactly through log.json.
struct QuatPose {
  double qw = 1.0, qx = 0.0, qy = 0.0, qz = 0.0;
  double tx = 0.0, ty = 0.0, tz = 0.0;
  /// Normalises the quaternion; tbv::Error(where, ...) if it is not finite or has zero norm.
  static QuatPose normalized(double qw, double qx, double qy, double qz, double tx, double ty, double tz,
                             const std::string& where);
  static QuatPose from_se3(const SE3& pose);
  SE3 to_se3() const;
  bool operator==(const QuatPose&) const = default;
};

struct CameraCalibration {
  std::string name;
  int width = 0;
  int height = 0;
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;
  double k1 = 0.0, k2 = 0.0, k3 = 0.0;  // information only (images are undistorted)
  QuatPose ego_SE3_camera;
  PinholeCamera camera() const;
  bool operator==(const CameraCalibration&) const = default;
};

struct SensorCalibration {
  std::string name;
  QuatPose ego_SE3_sensor;
  bool operator==(const SensorCalibration&) const = default;
};

struct Calibration {
  std::vector<CameraCalibration> cameras;  // rows present in both tables, sorted by name
  std::vector<SensorCalibration> lidars;   // egovehicle_SE3_sensor rows without intrinsics (up/down_lidar)
  const CameraCalibration* find_camera(const std::string& name) const;
  bool operator==(const Calibration&) const = default;
};

/// Reads both calibration tables. Errors: a missing column, a duplicate or empty sensor_name,
/// a bad quaternion (naming the sensor), non-positive sizes or focal lengths.
Calibration read_calibration(const std::filesystem::path& extrinsics_path,
                             const std::filesystem::path& intrinsics_path);

/// Reads city_SE3_egovehicle.feather (timestamp_ns int64, qw qx qy qz tx_m ty_m tz_m).
/// NaN / zero-norm quaternions and non-increasing timestamps are errors naming the row.
PoseTable read_pose_table(const std::filesystem::path& path);
PoseTable pose_table_from_bytes(const std::string& bytes, const std::string& where);

/// One LiDAR sweep, ego frame (float16 in the file, decoded to float).
struct LidarSweep {
  std::vector<float> x, y, z;
  std::vector<std::uint8_t> intensity;  // empty when the column is absent
  std::size_t size() const { return x.size(); }
};
/// Requires columns x, y, z (any float type); intensity is optional (uint8).
LidarSweep read_lidar_sweep(const std::filesystem::path& path);
LidarSweep lidar_sweep_from_bytes(const std::string& bytes, const std::string& where);

}  // namespace tbv
