#pragma once
// The real AV2 sample log 7fab2350 seen from its front-centre camera at the first sweep's pose:
// map, ground raster, calibration and that sweep's LiDAR (the log has no camera images; the image
// time is taken equal to the sweep time, so the depth map needs no motion compensation). Shared
// by the ego-view tests and tests/bench/egoview_bench.cpp.
#include <filesystem>
#include <string>
#include <vector>

#include "egoview/depth_map.h"
#include "log/calibration.h"
#include "map/ground_raster.h"
#include "map/vector_map.h"
#include "sample_data.h"

namespace tbv::testing {

inline constexpr std::int64_t kRealEgoSweepTs = 315966265259836000;

struct RealEgoScene {
  VectorMap map;
  GroundRaster ground;
  PinholeCamera camera;
  SE3 city_SE3_ego;
  std::vector<Eigen::Vector3f> points;  // the sweep, ego frame
  DepthMap depth;
};

/// Loads the scene from `data_dir` (the shared sample data root).
inline RealEgoScene load_real_ego_scene(const std::filesystem::path& data_dir) {
  const auto log = data_dir / "av2_sensor" / kSampleLogId;
  const std::string id = kSampleLogId;
  RealEgoScene s;
  s.map = VectorMap::load_file(log / "map" / ("log_map_archive_" + id + "____PIT_city_47896.json"));
  s.ground = GroundRaster::load(log / "map" / (id + "_ground_height_surface____PIT.npy"),
                                log / "map" / (id + "___img_Sim2_city.json"));
  const Calibration calibration = read_calibration(log / "calibration/egovehicle_SE3_sensor.feather",
                                                   log / "calibration/intrinsics.feather");
  s.camera = calibration.find_camera("ring_front_center")->camera();
  s.city_SE3_ego = read_pose_table(log / "city_SE3_egovehicle.feather").at(kRealEgoSweepTs, 0).pose;
  const LidarSweep sweep =
      read_lidar_sweep(log / "sensors/lidar" / (std::to_string(kRealEgoSweepTs) + ".feather"));
  s.points.reserve(sweep.size());
  for (std::size_t i = 0; i < sweep.size(); ++i) s.points.emplace_back(sweep.x[i], sweep.y[i], sweep.z[i]);
  s.depth = DepthMap::from_sweep(s.points, SE3(), s.camera);
  return s;
}

}  // namespace tbv::testing
