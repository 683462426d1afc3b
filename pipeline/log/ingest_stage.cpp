#include "log/ingest_stage.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <set>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "log/calibration.h"
#include "log/log_layout.h"
#include "log/official_frames.h"
#include "log/sensor_sync.h"
#include "map/ground_raster.h"
#include "map/vector_map.h"

namespace tbv {

IngestOptions IngestOptions::from_config(const Config& config) {
  IngestOptions o;
  o.settings.frame_spacing_m = config.option<double>("ingest.frame_spacing_m");
  o.settings.camera_sync_tolerance_ns =
      milliseconds_to_ns(config.option<double>("ingest.camera_sync_tolerance_ms"));
  o.settings.pose_interpolation_max_gap_ns =
      milliseconds_to_ns(config.option<double>("ingest.pose_interpolation_max_gap_ms"));
  o.settings.warmup_casts = config.option<int>("ingest.warmup_casts");
  o.settings.warmup_min_motion_m = config.option<double>("ingest.warmup_min_motion_m");
  o.required_cameras = config.option<std::vector<std::string>>("ingest.required_cameras");
  o.require_camera_images = config.option<bool>("ingest.require_camera_images");
  const std::string frames = config.option<std::string>("ingest.frames");
  o.frames =
      frames == "official" ? IngestOptions::FrameSource::Official : IngestOptions::FrameSource::Computed;
  o.official_frames_file = resolve_config_file(config, config.option<std::string>("ingest.official_frames"));
  return o;
}

std::string IngestStage::config_hash(const Config& config) const {
  const std::string sections = config.hash_of(config_sections());
  std::string list = "no list";
  try {
    const fs::path file = IngestOptions::from_config(config).official_frames_file;
    if (!file.empty()) list = sha256_file(file);
  } catch (const std::exception&) {
    list = "unreadable";  // the run itself reports the problem
  }
  return sha256_hex(sections + "\nofficial_frames " + list);
}

std::string IngestStage::description() const {
  return "Ingest: validate one raw AV2/TbV log per LOG_DIR and write OUT/<log_id>/ingest/log.json.\n"
         "Reads city_SE3_egovehicle.feather, calibration/*.feather, the three map/ files, every\n"
         "sensors/lidar/<ts>.feather (fully decoded: x, y, z required) and lists "
         "sensors/cameras/<cam>/<ts>.jpg.\n"
         "Writes the calibration, the image matched to each sweep (nearest within\n"
         "ingest.camera_sync_tolerance_ms), the pose at every sweep and matched image (exact, else\n"
         "interpolated within ingest.pose_interpolation_max_gap_ms and flagged), the frame list (a sweep\n"
         "with all ingest.required_cameras, more than ingest.frame_spacing_m from the last frame) and the\n"
         "warm-up cast schedule (ingest.warmup_casts, ingest.warmup_min_motion_m). A log without camera\n"
         "images is an error unless ingest.require_camera_images is false. With ingest.frames: official\n"
         "(default) a log listed in ingest.official_frames (the TbV evaluation frames) gets exactly those\n"
         "frames. Schema: docs/stages/ingest.md.";
}

namespace {

// Digests raw inputs as they are read, so every byte that shaped the shard is in the record.
class InputLog {
 public:
  explicit InputLog(fs::path log_dir) : log_dir_(std::move(log_dir)) {}
  // Reads a file once: its bytes feed both the parser and the digest.
  std::string read(const std::string& relative) {
    std::string bytes = read_file(log_dir_ / relative);
    digests_.push_back(FileDigest{relative, sha256_hex(bytes), bytes.size()});
    return bytes;
  }
  void digest(const std::string& relative) { digests_.push_back(digest_file(log_dir_ / relative, log_dir_)); }
  void add(FileDigest digest) { digests_.push_back(std::move(digest)); }
  std::vector<FileDigest> take() { return std::move(digests_); }

 private:
  fs::path log_dir_;
  std::vector<FileDigest> digests_;
};

// Images are hashed as a listing (relative path + size of every JPEG, sorted) rather than byte
// by byte: a TbV log holds thousands of images (gigabytes), released images are immutable per
// log, and any added, removed, renamed or re-encoded-to-another-size image still changes the
// digest. Hashing every JPEG would make ingest I/O-bound for no practical gain.
FileDigest image_listing_digest(const LogLayout& layout) {
  std::vector<const TimestampedFile*> images;
  for (const auto& [camera, files] : layout.cameras)
    for (const auto& file : files) images.push_back(&file);
  std::sort(images.begin(), images.end(), [](auto* a, auto* b) { return a->path < b->path; });
  Sha256 sha;
  std::uint64_t total = 0;
  for (const auto* image : images) {
    sha.update(fmt::format("{}\t{}\n", image->path, image->bytes));
    total += image->bytes;
  }
  return FileDigest{"sensors/cameras (listing: path and size of every image)", sha.hex_digest(), total};
}

void check_required_cameras(const LogLayout& layout, const Calibration& calibration,
                            const IngestOptions& options) {
  const std::string intrinsics = layout.file(layout.intrinsics).string();
  for (const auto& camera : options.required_cameras)
    if (!calibration.find_camera(camera))
      fail(intrinsics, "required camera '{}' has no calibration (intrinsics and egovehicle_SE3_sensor)",
           camera);
  if (!layout.has_camera_folders()) return;
  for (const auto& camera : options.required_cameras) {
    const auto found = layout.cameras.find(camera);
    const fs::path folder = layout.log_dir / "sensors" / "cameras" / camera;
    if (found == layout.cameras.end()) fail(folder.string(), "required camera folder is missing");
    if (found->second.empty()) fail(folder.string(), "required camera folder holds no images");
  }
}

// Cameras whose images take part in the sync: the configured cameras (the TbV ring) that have a
// folder. Other folders — AV2 logs also carry stereo_front_left/right — are left out, so that
// their images never reach the orthoimage; a folder without calibration is also left out.
std::vector<std::string> synced_cameras(const LogLayout& layout, const Calibration& calibration,
                                        const std::vector<std::string>& required,
                                        std::vector<std::string>& warnings) {
  std::vector<std::string> cameras;
  for (const auto& [camera, files] : layout.cameras) {
    if (std::find(required.begin(), required.end(), camera) == required.end()) {
      warnings.push_back(
          fmt::format("sensors/cameras/{}: not in ingest.required_cameras; its images are ignored", camera));
    } else if (calibration.find_camera(camera)) {
      cameras.push_back(camera);
    } else {
      warnings.push_back(
          fmt::format("sensors/cameras/{}: camera has no calibration; its images are ignored", camera));
    }
  }
  return cameras;
}

struct PoseCollector {
  const PoseTable& table;
  std::int64_t max_gap_ns;
  std::map<std::int64_t, ShardPose> used;

  // Records the pose at t; false when there is none (outside the table or across a gap).
  bool add(std::int64_t t) {
    if (used.count(t)) return true;
    const auto found = table.lookup(t, max_gap_ns);
    if (!found) return false;
    used[t] = ShardPose{t, QuatPose::from_se3(found->pose), found->interpolated};
    return true;
  }
};

}  // namespace

IngestBuild build_ingest_shard(const fs::path& log_dir, const std::string& log_id,
                               const IngestOptions& options) {
  IngestBuild build;
  std::vector<std::string>& warnings = build.warnings;
  IngestShard& shard = build.shard;
  const LogLayout layout = discover_log_layout(log_dir);
  warnings.insert(warnings.end(), layout.warnings.begin(), layout.warnings.end());
  InputLog inputs(log_dir);

  shard.log_id = log_id;
  shard.city = layout.city;
  shard.files = LogFiles{layout.poses,      layout.extrinsics,    layout.intrinsics,
                         layout.vector_map, layout.ground_height, layout.sim2};
  shard.required_cameras = options.required_cameras;
  shard.settings = options.settings;

  const PoseTable poses =
      pose_table_from_bytes(inputs.read(layout.poses), layout.file(layout.poses).string());
  shard.calibration = read_calibration(layout.file(layout.extrinsics), layout.file(layout.intrinsics));
  inputs.digest(layout.extrinsics);
  inputs.digest(layout.intrinsics);
  check_required_cameras(layout, shard.calibration, options);

  // The map files are only validated here; later stages load them again from the paths above.
  // A log's map covers the roads it drives: one without lanes is a damaged or wrong file, and
  // would give frames with nothing to rasterize or perturb.
  TBV_CHECK(!VectorMap::load_file(layout.file(layout.vector_map)).lane_segments.empty(),
            layout.file(layout.vector_map).string(), "the map has no lane segments");
  (void)GroundRaster::load(layout.file(layout.ground_height), layout.file(layout.sim2));
  inputs.digest(layout.vector_map);
  inputs.digest(layout.ground_height);
  inputs.digest(layout.sim2);

  shard.cameras_present = layout.has_camera_folders();
  if (!shard.cameras_present) {
    if (options.require_camera_images) fail(log_dir.string(), "sensors/cameras: no camera folders");
    warnings.push_back(
        "sensors/cameras: no camera images; frames are selected from poses alone "
        "(ingest.require_camera_images is false)");
  }
  const std::vector<std::string> cameras =
      synced_cameras(layout, shard.calibration, options.required_cameras, warnings);
  std::map<std::string, std::vector<std::int64_t>> image_times;
  for (const auto& camera : cameras)
    for (const auto& file : layout.cameras.at(camera)) image_times[camera].push_back(file.timestamp_ns);
  if (shard.cameras_present) inputs.add(image_listing_digest(layout));

  PoseCollector used_poses{poses, options.settings.pose_interpolation_max_gap_ns, {}};
  std::vector<SweepCandidate> candidates;
  std::size_t images_without_pose = 0;
  for (const auto& file : layout.sweeps) {
    ShardSweep sweep;
    sweep.timestamp_ns = file.timestamp_ns;
    sweep.path = file.path;
    // Sweeps are decoded in full (not just the footer): ~1 MB each, a few ms, and only a full
    // decode catches a corrupt compressed buffer before a later stage trips over it.
    sweep.points = lidar_sweep_from_bytes(inputs.read(file.path), layout.file(file.path).string()).size();
    sweep.pose_available = used_poses.add(file.timestamp_ns);
    for (const auto& camera : cameras) {
      const auto match =
          nearest_image(image_times[camera], file.timestamp_ns, options.settings.camera_sync_tolerance_ns);
      std::optional<ShardImage> image;
      if (match) {
        const TimestampedFile& jpg = layout.cameras.at(camera)[match->index];
        TBV_CHECK(jpg.bytes > 0, layout.file(jpg.path).string(), "image file is empty");
        if (used_poses.add(match->timestamp_ns)) {
          image = ShardImage{match->timestamp_ns, match->dt_ns, jpg.path};
        } else {
          ++images_without_pose;  // an image without a pose cannot be cast: the camera counts as missing
        }
      }
      sweep.images[camera] = image;
    }
    sweep.camera_complete = shard.cameras_present;
    for (const auto& camera : options.required_cameras) {
      const auto it = sweep.images.find(camera);
      if (it == sweep.images.end() || !it->second) sweep.camera_complete = false;
    }
    const bool cameras_ok = shard.cameras_present ? sweep.camera_complete : true;
    Eigen::Vector2d xy = Eigen::Vector2d::Zero();
    if (sweep.pose_available)
      xy = used_poses.used.at(file.timestamp_ns).city_SE3_ego.to_se3().translation().head<2>();
    candidates.push_back(SweepCandidate{file.timestamp_ns, sweep.pose_available && cameras_ok, xy});
    shard.sweeps.push_back(std::move(sweep));
  }
  // Sweeps outside the poses are left out and counted (sweeps_without_pose); none inside them
  // is a pose file that does not belong to the log, or a damaged one.
  const auto posed = std::count_if(shard.sweeps.begin(), shard.sweeps.end(),
                                   [](const ShardSweep& s) { return s.pose_available; });
  if (posed == 0)
    fail(layout.file(layout.poses).string(),
         "no LiDAR sweep has a pose: the poses span {} .. {} ns, the {} sweeps {} .. {} ns",
         poses.timestamps().front(), poses.timestamps().back(), layout.sweeps.size(),
         layout.sweeps.front().timestamp_ns, layout.sweeps.back().timestamp_ns);
  if (static_cast<std::size_t>(posed) < shard.sweeps.size())
    warnings.push_back(fmt::format("{} of {} sweeps are outside the poses ({} .. {} ns) and are not used",
                                   shard.sweeps.size() - static_cast<std::size_t>(posed), shard.sweeps.size(),
                                   poses.timestamps().front(), poses.timestamps().back()));
  if (images_without_pose > 0)
    warnings.push_back(
        fmt::format("{} matched image(s) have no pose and count as missing", images_without_pose));

  const FrameSelectionOptions selection{options.settings.frame_spacing_m, options.settings.warmup_casts,
                                        options.settings.warmup_min_motion_m};
  const std::vector<std::int64_t>* official = nullptr;
  std::optional<OfficialFrames> official_frames;
  if (!options.official_frames_file.empty()) {
    official_frames = OfficialFrames::load(options.official_frames_file);
    official = official_frames->find(log_id);
  }
  SweepSchedule schedule;
  if (official && options.frames == IngestOptions::FrameSource::Official) {
    std::vector<bool> has_pose;
    for (const auto& sweep : shard.sweeps) has_pose.push_back(sweep.pose_available);
    schedule = schedule_sweeps_with_frames(
        candidates,
        frames_at_timestamps(candidates, has_pose, *official, options.official_frames_file.string()),
        selection);
    build.frame_source = "official";
  } else {
    schedule = schedule_sweeps(candidates, selection);
  }
  if (official) {
    build.official_frames = official->size();
    std::vector<std::int64_t> selected;
    for (std::size_t i = 0; i < candidates.size(); ++i)
      if (schedule.is_frame[i]) selected.push_back(candidates[i].timestamp_ns);
    build.frames_differing_from_official = count_differences(selected, *official);
    if (build.frame_source == "computed" && *build.frames_differing_from_official > 0)
      warnings.push_back(fmt::format("{} computed frame(s) differ from the {} official frames of {}",
                                     *build.frames_differing_from_official, official->size(),
                                     options.official_frames_file.string()));
  }
  for (std::size_t i = 0; i < shard.sweeps.size(); ++i) {
    ShardSweep& sweep = shard.sweeps[i];
    sweep.is_frame = schedule.is_frame[i];
    sweep.is_cast = schedule.is_cast[i];
    if (sweep.is_frame)
      shard.frames.push_back(ShardFrame{static_cast<int>(shard.frames.size()), sweep.timestamp_ns, i,
                                        used_poses.used.at(sweep.timestamp_ns).city_SE3_ego});
    else if (sweep.is_cast)
      shard.warmup_casts.push_back(ShardCast{sweep.timestamp_ns, i});
  }
  for (auto& [t, pose] : used_poses.used) shard.poses.push_back(pose);

  for (const auto& [camera, files] : layout.cameras) build.images_per_camera[camera] = files.size();
  build.inputs = inputs.take();
  if (official_frames)
    build.inputs.push_back(FileDigest{options.official_frames_file.filename().string() + " (official frames)",
                                      official_frames->sha256, fs::file_size(options.official_frames_file)});
  return build;
}

StageOutcome IngestStage::run(const StageContext& context) {
  const IngestOptions options = IngestOptions::from_config(context.config);
  StageOutcome outcome;
  IngestBuild build = build_ingest_shard(context.log_dir, context.log_id, options);
  const IngestShard& shard = build.shard;
  const std::vector<std::string>& warnings = build.warnings;
  outcome.inputs = std::move(build.inputs);
  for (const auto& warning : warnings) spdlog::warn("{}: {}", context.log_id, warning);
  write_ingest_shard(context.staging_dir, shard);

  nlohmann::json images = nlohmann::json::object();
  std::size_t matched = 0, complete = 0, without_pose = 0;
  for (const auto& sweep : shard.sweeps) {
    complete += sweep.camera_complete ? 1 : 0;
    without_pose += sweep.pose_available ? 0 : 1;
    for (const auto& [camera, image] : sweep.images) matched += image ? 1 : 0;
  }
  for (const auto& [camera, count] : build.images_per_camera) images[camera] = count;
  const auto interpolated = std::count_if(shard.poses.begin(), shard.poses.end(),
                                          [](const ShardPose& p) { return p.interpolated; });
  outcome.summary = {
      {"city", shard.city},
      {"sweeps", shard.sweeps.size()},
      {"sweeps_camera_complete", complete},
      {"sweeps_without_pose", without_pose},
      {"cameras_present", shard.cameras_present},
      {"images", images},
      {"matched_images", matched},
      {"frames", shard.frames.size()},
      {"frame_source", build.frame_source},
      {"official_frames", build.official_frames ? nlohmann::json(*build.official_frames) : nullptr},
      {"frames_differing_from_official", build.frames_differing_from_official
                                             ? nlohmann::json(*build.frames_differing_from_official)
                                             : nullptr},
      {"warmup_casts", shard.warmup_casts.size()},
      {"poses", shard.poses.size()},
      {"interpolated_poses", interpolated},
      {"warnings", warnings.size()}};
  outcome.summary_line =
      fmt::format("{} sweeps, {} {} frames, {} warm-up casts, {} interpolated poses{}", shard.sweeps.size(),
                  shard.frames.size(), build.frame_source, shard.warmup_casts.size(), interpolated,
                  shard.cameras_present ? "" : ", no camera images");
  return outcome;
}

}  // namespace tbv
