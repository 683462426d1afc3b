#include "sim/sensor_rig.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/hash.h"
#include "sim/lidar_simulator.h"

namespace tbv::sim {

namespace {

/// ego_R_cam for a camera looking along yaw (CCW from ego +x), pitched down by `pitch`, rolled
/// by `roll` about its optical axis. Camera frame: x right, y down, z forward.
Eigen::Matrix3d camera_rotation(double yaw_deg, double pitch_down_deg, double roll_deg) {
  const double yaw = yaw_deg * M_PI / 180, pitch = pitch_down_deg * M_PI / 180;
  const Eigen::Vector3d z(std::cos(yaw) * std::cos(pitch), std::sin(yaw) * std::cos(pitch), -std::sin(pitch));
  const Eigen::Vector3d x0(std::sin(yaw), -std::cos(yaw), 0.0);
  const Eigen::Vector3d y0 = z.cross(x0);
  Eigen::Matrix3d R;
  R.col(0) = x0;
  R.col(1) = y0;
  R.col(2) = z;
  return R * Eigen::AngleAxisd(roll_deg * M_PI / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
}

struct CamSpec {
  const char* name;
  double yaw, pitch, roll, x, y, z;
  int phase_ns;
};

// Mounting positions around the roof (ego origin = rear axle centre), yaws of the real rig.
const CamSpec kCams[] = {
    {"ring_front_center", 0.0, 1.2, 0.10, 1.63, 0.00, 1.43, 24'927'216},
    {"ring_front_left", 44.9, 2.0, -0.15, 1.55, 0.26, 1.40, 16'683'731},
    {"ring_front_right", -45.0, 2.1, 0.12, 1.55, -0.26, 1.40, 31'301'187},
    {"ring_rear_left", 153.1, 2.4, 0.20, 0.30, 0.28, 1.41, 2'412'902},
    {"ring_rear_right", -152.8, 2.3, -0.18, 0.30, -0.28, 1.41, 45'577'244},
    {"ring_side_left", 99.2, 2.2, 0.05, 1.05, 0.41, 1.39, 9'547'318},
    {"ring_side_right", -98.9, 2.2, -0.07, 1.05, -0.41, 1.39, 38'442'605},
};

}  // namespace

const std::vector<std::string>& tbv_camera_order() {
  static const std::vector<std::string> order = {"ring_front_center", "ring_front_left", "ring_front_right",
                                                 "ring_rear_left",    "ring_rear_right", "ring_side_left",
                                                 "ring_side_right"};
  return order;
}

nlohmann::json pose_to_json(const SE3& pose) {
  const Eigen::Quaterniond q = pose.quaternion().normalized();
  return {{"qw", q.w()},
          {"qx", q.x()},
          {"qy", q.y()},
          {"qz", q.z()},
          {"tx_m", pose.translation().x()},
          {"ty_m", pose.translation().y()},
          {"tz_m", pose.translation().z()}};
}

SE3 pose_from_json(const nlohmann::json& j) {
  return SE3::from_quaternion(j.at("qw"), j.at("qx"), j.at("qy"), j.at("qz"), j.at("tx_m"), j.at("ty_m"),
                              j.at("tz_m"));
}

nlohmann::json camera_to_json(const SimCamera& c) {
  return {{"name", c.name},
          {"width_px", c.width},
          {"height_px", c.height},
          {"fx_px", c.fx},
          {"fy_px", c.fy},
          {"cx_px", c.cx},
          {"cy_px", c.cy},
          {"egovehicle_SE3_camera", pose_to_json(c.ego_SE3_cam)},
          {"phase_offset_ns", c.phase_offset_ns}};
}

SimCamera camera_from_json(const nlohmann::json& j) {
  SimCamera c;
  c.name = j.at("name");
  c.width = j.at("width_px");
  c.height = j.at("height_px");
  c.fx = j.at("fx_px");
  c.fy = j.at("fy_px");
  c.cx = j.at("cx_px");
  c.cy = j.at("cy_px");
  c.ego_SE3_cam = pose_from_json(j.at("egovehicle_SE3_camera"));
  c.phase_offset_ns = j.value("phase_offset_ns", c.phase_offset_ns);
  return c;
}

SensorRig procedural_rig() {
  SensorRig rig;
  int i = 0;
  for (const CamSpec& s : kCams) {
    SimCamera c;
    c.name = s.name;
    c.ego_SE3_cam = SE3(camera_rotation(s.yaw, s.pitch, s.roll), Eigen::Vector3d(s.x, s.y, s.z));
    c.phase_offset_ns = s.phase_ns;
    if (c.name == "ring_front_center") {
      c.width = 1550;
      c.height = 2048;
      c.fx = c.fy = 1686.2;
      c.cx = 771.31;   // not W/2 = 775: a pipeline using the image centre is caught
      c.cy = 1030.47;  // not H/2 = 1024
    } else {
      c.width = 1024;
      c.height = 775;
      c.fx = c.fy = 842.1 + 0.35 * i;
      c.cx = 509.62 + 0.9 * i;  // W/2 = 512
      c.cy = 391.88 - 0.7 * i;  // H/2 = 387.5
    }
    c.k1 = -0.2441;
    c.k2 = -0.0915;
    c.k3 = 0.1803;
    rig.cameras.push_back(c);
    ++i;
  }
  SimLidar up{"up_lidar",
              SE3(Eigen::AngleAxisd(-0.0102, Eigen::Vector3d::UnitZ()).toRotationMatrix(), {1.35, 0.0, 1.64}),
              default_beam_elevations_deg(), 0};
  SimLidar down{"down_lidar",
                SE3((Eigen::AngleAxisd(0.0071, Eigen::Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(M_PI, Eigen::Vector3d::UnitX()))
                        .toRotationMatrix(),
                    {1.35, 0.0, 1.53}),
                default_beam_elevations_deg(), 32};
  rig.lidars = {up, down};
  return rig;
}

SensorRig rig_from_log(const std::filesystem::path& log_dir) {
  const auto intr = feather::Table::read_file(log_dir / "calibration" / "intrinsics.feather");
  const auto extr = feather::Table::read_file(log_dir / "calibration" / "egovehicle_SE3_sensor.feather");
  std::map<std::string, SE3> poses;
  const auto names = extr.strings("sensor_name");
  const auto qw = extr.doubles("qw"), qx = extr.doubles("qx"), qy = extr.doubles("qy"),
             qz = extr.doubles("qz");
  const auto tx = extr.doubles("tx_m"), ty = extr.doubles("ty_m"), tz = extr.doubles("tz_m");
  for (std::size_t i = 0; i < names.size(); ++i)
    poses[names[i]] = SE3::from_quaternion(qw[i], qx[i], qy[i], qz[i], tx[i], ty[i], tz[i], extr.source());
  SensorRig rig = procedural_rig();  // phases and lidar beams; geometry replaced below
  const auto cam_names = intr.strings("sensor_name");
  const auto fx = intr.doubles("fx_px"), fy = intr.doubles("fy_px"), cx = intr.doubles("cx_px"),
             cy = intr.doubles("cy_px");
  const auto k1 = intr.doubles("k1"), k2 = intr.doubles("k2"), k3 = intr.doubles("k3");
  const auto hh = intr.doubles("height_px"), ww = intr.doubles("width_px");
  for (SimCamera& c : rig.cameras) {
    const auto it = std::find(cam_names.begin(), cam_names.end(), c.name);
    TBV_CHECK(it != cam_names.end() && poses.count(c.name), intr.source(), "camera '{}' is missing", c.name);
    const std::size_t i = static_cast<std::size_t>(it - cam_names.begin());
    // TbV ships the six non-front cameras at half resolution: halve a full-resolution AV2 rig.
    const double s = (c.name != "ring_front_center" && ww[i] > 1500) ? 0.5 : 1.0;
    c.fx = fx[i] * s;
    c.fy = fy[i] * s;
    c.cx = cx[i] * s;
    c.cy = cy[i] * s;
    c.k1 = k1[i];
    c.k2 = k2[i];
    c.k3 = k3[i];
    c.width = static_cast<int>(std::lround(ww[i] * s));
    c.height = static_cast<int>(std::lround(hh[i] * s));
    c.ego_SE3_cam = poses.at(c.name);
  }
  for (SimLidar& l : rig.lidars) {
    TBV_CHECK(poses.count(l.name), extr.source(), "sensor '{}' is missing", l.name);
    l.ego_SE3_lidar = poses.at(l.name);
  }
  return rig;
}

void add_pandas_metadata(feather::Table& table) {
  nlohmann::json cols = nlohmann::json::array();
  for (const auto& c : table.columns()) {
    const std::string t(feather::type_name(c.type()));
    const std::string pandas = t == "utf8" ? "unicode" : t;
    cols.push_back({{"name", c.name()},
                    {"field_name", c.name()},
                    {"pandas_type", pandas},
                    {"numpy_type", t == "utf8" ? "object" : t},
                    {"metadata", nullptr}});
  }
  const nlohmann::json meta = {{"index_columns", nlohmann::json::array()},
                               {"column_indexes", nlohmann::json::array()},
                               {"columns", cols},
                               {"creator", {{"library", "tbvgen-sim"}, {"version", "0.1.0"}}},
                               {"pandas_version", "1.3.5"}};
  table.add_metadata("pandas", meta.dump());
}

feather::Table intrinsics_table(const SensorRig& rig) {
  std::vector<std::string> names;
  std::vector<double> fx, fy, cx, cy, k1, k2, k3;
  std::vector<std::uint16_t> h, w;
  for (const auto& name : tbv_camera_order()) {
    const SimCamera* c = rig.find_camera(name);
    TBV_CHECK(c != nullptr, "sim rig", "camera '{}' missing", name);
    names.push_back(name);
    fx.push_back(c->fx);
    fy.push_back(c->fy);
    cx.push_back(c->cx);
    cy.push_back(c->cy);
    k1.push_back(c->k1);
    k2.push_back(c->k2);
    k3.push_back(c->k3);
    h.push_back(static_cast<std::uint16_t>(c->height));
    w.push_back(static_cast<std::uint16_t>(c->width));
  }
  feather::Table t;
  t.add_column(feather::Column::utf8("sensor_name", names));
  t.add_column(feather::Column::float64s("fx_px", fx));
  t.add_column(feather::Column::float64s("fy_px", fy));
  t.add_column(feather::Column::float64s("cx_px", cx));
  t.add_column(feather::Column::float64s("cy_px", cy));
  t.add_column(feather::Column::float64s("k1", k1));
  t.add_column(feather::Column::float64s("k2", k2));
  t.add_column(feather::Column::float64s("k3", k3));
  t.add_column(feather::Column::uint16s("height_px", h));
  t.add_column(feather::Column::uint16s("width_px", w));
  add_pandas_metadata(t);
  return t;
}

feather::Table extrinsics_table(const SensorRig& rig) {
  std::vector<std::string> names;
  std::vector<double> q[4], tr[3];
  auto add = [&](const std::string& name, const SE3& pose) {
    names.push_back(name);
    Eigen::Quaterniond quat = pose.quaternion();
    quat.normalize();
    q[0].push_back(quat.w());
    q[1].push_back(quat.x());
    q[2].push_back(quat.y());
    q[3].push_back(quat.z());
    for (int i = 0; i < 3; ++i) tr[i].push_back(pose.translation()[i]);
  };
  for (const auto& name : tbv_camera_order()) add(name, rig.find_camera(name)->ego_SE3_cam);
  for (const auto& l : rig.lidars) add(l.name, l.ego_SE3_lidar);
  feather::Table t;
  t.add_column(feather::Column::utf8("sensor_name", names));
  const char* qn[4] = {"qw", "qx", "qy", "qz"};
  const char* tn[3] = {"tx_m", "ty_m", "tz_m"};
  for (int i = 0; i < 4; ++i) t.add_column(feather::Column::float64s(qn[i], q[i]));
  for (int i = 0; i < 3; ++i) t.add_column(feather::Column::float64s(tn[i], tr[i]));
  add_pandas_metadata(t);
  return t;
}

SensorSchedule make_schedule(std::int64_t start_ns, double duration_s, const SensorRig& rig,
                             double camera_rate_hz, double lidar_rate_hz, std::uint64_t seed) {
  SensorSchedule s;
  const auto end_ns = start_ns + static_cast<std::int64_t>(std::llround(duration_s * 1e9));
  const auto lidar_period = static_cast<std::int64_t>(std::llround(1e9 / lidar_rate_hz));
  const auto cam_period = static_cast<std::int64_t>(std::llround(1e9 / camera_rate_hz));
  for (std::int64_t k = 0;; ++k) {
    const std::int64_t jitter =
        1000 *
        static_cast<std::int64_t>(mix64(hash_combine(seed, 1000 + static_cast<std::uint64_t>(k))) % 300);
    const std::int64_t ts = start_ns + k * lidar_period + jitter;
    if (ts >= end_ns) break;
    s.lidar.push_back(ts);
  }
  for (const auto& cam : rig.cameras) {
    auto& list = s.cameras[cam.name];
    const std::uint64_t cam_seed = hash_combine(seed, stable_hash64(cam.name));
    for (std::int64_t j = 0;; ++j) {
      const std::int64_t jitter =
          static_cast<std::int64_t>(mix64(hash_combine(cam_seed, static_cast<std::uint64_t>(j))) % 9000);
      const std::int64_t ts = start_ns + cam.phase_offset_ns + j * cam_period + jitter;
      if (ts >= end_ns) break;
      list.push_back(ts);
    }
  }
  s.all = s.lidar;
  for (const auto& [name, list] : s.cameras) s.all.insert(s.all.end(), list.begin(), list.end());
  std::sort(s.all.begin(), s.all.end());
  s.all.erase(std::unique(s.all.begin(), s.all.end()), s.all.end());
  return s;
}

}  // namespace tbv::sim
