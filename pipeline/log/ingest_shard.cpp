#include "log/ingest_shard.h"

#include <algorithm>

#include "core/error.h"
#include "core/files.h"

namespace tbv {

using nlohmann::json;

const ShardPose* IngestShard::find_pose(std::int64_t timestamp_ns) const {
  const auto it = std::lower_bound(poses.begin(), poses.end(), timestamp_ns,
                                   [](const ShardPose& p, std::int64_t t) { return p.timestamp_ns < t; });
  return it != poses.end() && it->timestamp_ns == timestamp_ns ? &*it : nullptr;
}

SE3 IngestShard::city_SE3_ego(std::int64_t timestamp_ns) const {
  const ShardPose* pose = find_pose(timestamp_ns);
  if (!pose) fail(log_id, "no pose at {} in the ingest shard", timestamp_ns);
  return pose->city_SE3_ego.to_se3();
}

PinholeCamera IngestShard::camera(const std::string& name) const {
  const CameraCalibration* found = calibration.find_camera(name);
  if (!found) fail(log_id, "camera '{}' is not calibrated", name);
  return found->camera();
}

// ---------------------------------------------------------------- writing

namespace {

json quat_pose_json(const QuatPose& p) {
  return json{{"qw", p.qw}, {"qx", p.qx}, {"qy", p.qy}, {"qz", p.qz},
              {"tx", p.tx}, {"ty", p.ty}, {"tz", p.tz}};
}

json camera_json(const CameraCalibration& c) {
  return json{{"name", c.name},
              {"width", c.width},
              {"height", c.height},
              {"fx", c.fx},
              {"fy", c.fy},
              {"cx", c.cx},
              {"cy", c.cy},
              {"k1", c.k1},
              {"k2", c.k2},
              {"k3", c.k3},
              {"ego_SE3_sensor", quat_pose_json(c.ego_SE3_camera)}};
}

json sweep_json(const ShardSweep& s) {
  json images = json::object();
  for (const auto& [camera, image] : s.images)
    images[camera] =
        image ? json{{"timestamp_ns", image->timestamp_ns}, {"dt_ns", image->dt_ns}, {"path", image->path}}
              : json(nullptr);
  return json{{"timestamp_ns", s.timestamp_ns},
              {"path", s.path},
              {"points", s.points},
              {"pose_available", s.pose_available},
              {"camera_complete", s.camera_complete},
              {"is_frame", s.is_frame},
              {"is_cast", s.is_cast},
              {"images", images}};
}

}  // namespace

json to_json(const IngestShard& shard) {
  json out;
  out["schema"] = kIngestSchemaName;
  out["schema_version"] = shard.schema_version;
  out["log_id"] = shard.log_id;
  out["city"] = shard.city;
  out["files"] = json{{"poses", shard.files.poses},
                      {"extrinsics", shard.files.extrinsics},
                      {"intrinsics", shard.files.intrinsics},
                      {"vector_map", shard.files.vector_map},
                      {"ground_height", shard.files.ground_height},
                      {"sim2", shard.files.sim2}};
  out["cameras_present"] = shard.cameras_present;
  out["required_cameras"] = shard.required_cameras;
  const IngestSettings& s = shard.settings;
  out["settings"] = json{{"frame_spacing_m", s.frame_spacing_m},
                         {"camera_sync_tolerance_ns", s.camera_sync_tolerance_ns},
                         {"pose_interpolation_max_gap_ns", s.pose_interpolation_max_gap_ns},
                         {"warmup_casts", s.warmup_casts},
                         {"warmup_min_motion_m", s.warmup_min_motion_m}};
  out["cameras"] = json::array();
  for (const auto& c : shard.calibration.cameras) out["cameras"].push_back(camera_json(c));
  out["lidars"] = json::array();
  for (const auto& l : shard.calibration.lidars)
    out["lidars"].push_back(json{{"name", l.name}, {"ego_SE3_sensor", quat_pose_json(l.ego_SE3_sensor)}});
  out["sweeps"] = json::array();
  for (const auto& sweep : shard.sweeps) out["sweeps"].push_back(sweep_json(sweep));
  out["poses"] = json::array();
  for (const auto& p : shard.poses) {
    json row = quat_pose_json(p.city_SE3_ego);
    row["timestamp_ns"] = p.timestamp_ns;
    row["interpolated"] = p.interpolated;
    out["poses"].push_back(row);
  }
  out["frames"] = json::array();
  for (const auto& f : shard.frames)
    out["frames"].push_back(json{{"index", f.index},
                                 {"timestamp_ns", f.timestamp_ns},
                                 {"sweep_index", f.sweep_index},
                                 {"city_SE3_ego", quat_pose_json(f.city_SE3_ego)}});
  out["warmup_casts"] = json::array();
  for (const auto& c : shard.warmup_casts)
    out["warmup_casts"].push_back(json{{"timestamp_ns", c.timestamp_ns}, {"sweep_index", c.sweep_index}});
  return out;
}

// ---------------------------------------------------------------- reading

namespace {

// Strict field access: a missing key or a wrong type names the key.
class Reader {
 public:
  Reader(const json& node, std::string where) : node_(node), where_(std::move(where)) {
    if (!node_.is_object()) fail(where_, "expected a JSON object");
  }
  const json& field(const char* key) const {
    const auto it = node_.find(key);
    if (it == node_.end()) fail(where_, "key '{}' is missing", key);
    return *it;
  }
  std::int64_t int64(const char* key) const {
    const json& v = field(key);
    if (!v.is_number_integer()) fail(where_, "key '{}' must be an integer (got {})", key, v.dump());
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(INT64_MAX))
      fail(where_, "key '{}' does not fit int64", key);
    return v.get<std::int64_t>();
  }
  std::size_t index(const char* key) const {
    const std::int64_t v = int64(key);
    if (v < 0) fail(where_, "key '{}' must not be negative", key);
    return static_cast<std::size_t>(v);
  }
  int small_int(const char* key) const {
    const std::int64_t v = int64(key);
    if (v < INT32_MIN || v > INT32_MAX) fail(where_, "key '{}' is out of range", key);
    return static_cast<int>(v);
  }
  double number(const char* key) const {
    const json& v = field(key);
    if (!v.is_number()) fail(where_, "key '{}' must be a number (got {})", key, v.dump());
    return v.get<double>();
  }
  bool boolean(const char* key) const {
    const json& v = field(key);
    if (!v.is_boolean()) fail(where_, "key '{}' must be true or false", key);
    return v.get<bool>();
  }
  std::string string(const char* key) const {
    const json& v = field(key);
    if (!v.is_string()) fail(where_, "key '{}' must be a string", key);
    return v.get<std::string>();
  }
  const json& array(const char* key) const {
    const json& v = field(key);
    if (!v.is_array()) fail(where_, "key '{}' must be an array", key);
    return v;
  }
  std::string at(const char* key, std::size_t i) const { return fmt::format("{}: {}[{}]", where_, key, i); }
  std::string at(const char* key) const { return fmt::format("{}: {}", where_, key); }

 private:
  const json& node_;
  std::string where_;
};

QuatPose read_quat_pose(const json& node, const std::string& where) {
  const Reader r(node, where);
  const QuatPose stored{r.number("qw"), r.number("qx"), r.number("qy"), r.number("qz"),
                        r.number("tx"), r.number("ty"), r.number("tz")};
  // Validate (finite, non-zero norm) but keep the stored values bit for bit: they were written
  // normalised, and re-normalising could change the last bit and break write -> read equality.
  (void)QuatPose::normalized(stored.qw, stored.qx, stored.qy, stored.qz, stored.tx, stored.ty, stored.tz,
                             where);
  return stored;
}

CameraCalibration read_camera(const json& node, const std::string& where) {
  const Reader r(node, where);
  CameraCalibration c;
  c.name = r.string("name");
  c.width = r.small_int("width");
  c.height = r.small_int("height");
  c.fx = r.number("fx");
  c.fy = r.number("fy");
  c.cx = r.number("cx");
  c.cy = r.number("cy");
  c.k1 = r.number("k1");
  c.k2 = r.number("k2");
  c.k3 = r.number("k3");
  c.ego_SE3_camera = read_quat_pose(r.field("ego_SE3_sensor"), r.at("ego_SE3_sensor"));
  return c;
}

ShardSweep read_sweep(const json& node, const std::string& where) {
  const Reader r(node, where);
  ShardSweep s;
  s.timestamp_ns = r.int64("timestamp_ns");
  s.path = r.string("path");
  s.points = r.index("points");
  s.pose_available = r.boolean("pose_available");
  s.camera_complete = r.boolean("camera_complete");
  s.is_frame = r.boolean("is_frame");
  s.is_cast = r.boolean("is_cast");
  const json& images = r.field("images");
  if (!images.is_object()) fail(where, "key 'images' must be an object");
  for (const auto& [camera, image] : images.items()) {
    if (image.is_null()) {
      s.images[camera] = std::nullopt;
      continue;
    }
    const Reader ir(image, fmt::format("{}: images.{}", where, camera));
    s.images[camera] = ShardImage{ir.int64("timestamp_ns"), ir.int64("dt_ns"), ir.string("path")};
  }
  return s;
}

template <typename T, typename F>
std::vector<T> read_list(const Reader& r, const char* key, F&& read_one) {
  std::vector<T> out;
  const json& list = r.array(key);
  for (std::size_t i = 0; i < list.size(); ++i) out.push_back(read_one(list[i], r.at(key, i)));
  return out;
}

}  // namespace

IngestShard ingest_shard_from_json(const json& root, const std::string& where) {
  const Reader r(root, where);
  if (r.string("schema") != kIngestSchemaName)
    fail(where, "not an ingest shard (schema '{}')", r.string("schema"));
  IngestShard shard;
  shard.schema_version = r.small_int("schema_version");
  if (shard.schema_version != kIngestSchemaVersion)
    fail(where, "schema_version {} is not supported (this build reads {})", shard.schema_version,
         kIngestSchemaVersion);
  shard.log_id = r.string("log_id");
  shard.city = r.string("city");
  const Reader files(r.field("files"), r.at("files"));
  shard.files =
      LogFiles{files.string("poses"),      files.string("extrinsics"),    files.string("intrinsics"),
               files.string("vector_map"), files.string("ground_height"), files.string("sim2")};
  shard.cameras_present = r.boolean("cameras_present");
  for (const json& name : r.array("required_cameras")) {
    if (!name.is_string()) fail(where, "required_cameras must hold strings");
    shard.required_cameras.push_back(name.get<std::string>());
  }
  const Reader settings(r.field("settings"), r.at("settings"));
  shard.settings =
      IngestSettings{settings.number("frame_spacing_m"), settings.int64("camera_sync_tolerance_ns"),
                     settings.int64("pose_interpolation_max_gap_ns"), settings.small_int("warmup_casts"),
                     settings.number("warmup_min_motion_m")};
  shard.calibration.cameras = read_list<CameraCalibration>(r, "cameras", read_camera);
  shard.calibration.lidars =
      read_list<SensorCalibration>(r, "lidars", [](const json& node, const std::string& w) {
        const Reader lr(node, w);
        return SensorCalibration{lr.string("name"),
                                 read_quat_pose(lr.field("ego_SE3_sensor"), lr.at("ego_SE3_sensor"))};
      });
  shard.sweeps = read_list<ShardSweep>(r, "sweeps", read_sweep);
  shard.poses = read_list<ShardPose>(r, "poses", [](const json& node, const std::string& w) {
    const Reader pr(node, w);
    return ShardPose{pr.int64("timestamp_ns"), read_quat_pose(node, w), pr.boolean("interpolated")};
  });
  for (std::size_t i = 1; i < shard.poses.size(); ++i)
    if (shard.poses[i].timestamp_ns <= shard.poses[i - 1].timestamp_ns)
      fail(where, "poses[{}]: timestamps are not strictly increasing", i);
  const std::size_t n_sweeps = shard.sweeps.size();
  shard.frames = read_list<ShardFrame>(r, "frames", [n_sweeps](const json& node, const std::string& w) {
    const Reader fr(node, w);
    ShardFrame f{fr.small_int("index"), fr.int64("timestamp_ns"), fr.index("sweep_index"),
                 read_quat_pose(fr.field("city_SE3_ego"), fr.at("city_SE3_ego"))};
    if (f.sweep_index >= n_sweeps) fail(w, "sweep_index {} is out of range", f.sweep_index);
    return f;
  });
  shard.warmup_casts =
      read_list<ShardCast>(r, "warmup_casts", [n_sweeps](const json& node, const std::string& w) {
        const Reader cr(node, w);
        ShardCast c{cr.int64("timestamp_ns"), cr.index("sweep_index")};
        if (c.sweep_index >= n_sweeps) fail(w, "sweep_index {} is out of range", c.sweep_index);
        return c;
      });
  return shard;
}

void write_ingest_shard(const std::filesystem::path& dir, const IngestShard& shard) {
  write_file_atomic(dir / kIngestShardFile, to_json(shard).dump(2) + "\n");
}

IngestShard load_ingest_shard(const std::filesystem::path& dir) {
  const std::filesystem::path path = dir / kIngestShardFile;
  const std::string text = read_file(path);
  json root = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (root.is_discarded()) fail(path.string(), "not valid JSON");
  return ingest_shard_from_json(root, path.string());
}

}  // namespace tbv
