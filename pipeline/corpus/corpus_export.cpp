#include "corpus/corpus_export.h"

#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <oneapi/tbb/global_control.h>
#include <oneapi/tbb/parallel_for.h>
#include <spdlog/spdlog.h>
#include <stdio.h>  // renameat2 (glibc >= 2.28)
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <map>
#include <memory>
#include <optional>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "core/log_id.h"
#include "core/logging.h"
#include "core/stage_outputs.h"
#include "core/stage_runner.h"
#include "core/tool_cli.h"
#include "core/version.h"
#include "formats/image_io.h"
#include "log/ingest_shard.h"
#include "map/change_type.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

std::string reference_name_problem(std::string_view log_id, std::int64_t timestamp_ns) {
  if (log_id.find("_rgb") != std::string_view::npos)
    return fmt::format("log id '{}' contains '_rgb', which the reference's name parsing cannot represent",
                       log_id);
  if (log_id.find("_315") != std::string_view::npos)
    return fmt::format("log id '{}' contains '_315', which the reference's name parsing cannot represent",
                       log_id);
  const std::string ts = std::to_string(timestamp_ns);
  if (ts.rfind("315", 0) != 0)
    return fmt::format("timestamp {} does not start with 315, which the reference's name parsing needs", ts);
  return {};
}

namespace {

/// One file of the export: made from `source` by linking it or by re-encoding it as JPEG.
struct ExportFile {
  fs::path source;
  fs::path target;  // relative to the export root
  bool encode = false;
};

std::optional<json> read_json_if_exists(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  try {
    return json::parse(read_file(path));
  } catch (const json::exception& e) {
    fail(path.string(), "malformed JSON: {}", e.what());
  }
}

json read_json(const fs::path& path) {
  auto doc = read_json_if_exists(path);
  if (!doc) fail(path.string(), "missing");
  return *doc;
}

void require_name(std::string_view log_id, std::int64_t ts) {
  if (const std::string problem = reference_name_problem(log_id, ts); !problem.empty())
    fail("", "{}", problem);
}

/// Whether the sidecar of a negative says the variant exists (status at `pointer` is "ok").
bool variant_exists(const fs::path& sidecar, const json::json_pointer& pointer) {
  const auto doc = read_json_if_exists(sidecar);
  return doc && doc->value(pointer, std::string()) == "ok";
}

/// The BEV files of one frame: the orthoimage and one map per variant that exists.
void plan_bev_frame(const fs::path& log_out, const std::string& log_id, std::int64_t timestamp,
                    bool eval_split, std::vector<ExportFile>& files) {
  const std::string ts = std::to_string(timestamp);
  const fs::path bev = fs::path("rendered") / kBevFolder;
  const fs::path sensor = stage_frame_file(log_out / "ortho", timestamp, "sensor");
  files.push_back({sensor,
                   bev / fmt::format("{}_{}_rgb_interpTruelinear_projmethodray_tracing.jpg", log_id, ts),
                   sensor.extension() != ".jpg"});
  for (ChangeType variant : kAllVariants) {
    const std::string name(to_string(variant));
    fs::path map = log_out / "rasterize" / (ts + ".map.png");
    if (variant != ChangeType::NoChange) {
      if (eval_split) continue;  // the reference evaluates val/test on no_change maps only
      if (!variant_exists(log_out / "perturb" / (ts + "." + name + ".json"), json::json_pointer("/status")))
        continue;
      map = log_out / "perturb" / (ts + "." + name + ".map.png");
    }
    files.push_back({map, bev / name / fmt::format("{}_{}_vectormap.jpg", log_id, ts), true});
  }
}

/// The ego-view files of one rendered frame: one map per variant, named by the camera timestamp,
/// and the camera image under tbv_dataroot.
void plan_ego_frame(const fs::path& log_out, const std::string& log_id, const std::string& camera,
                    const json& frame, bool eval_split, std::vector<ExportFile>& files) {
  const std::string ts = std::to_string(frame.at("timestamp_ns").get<std::int64_t>());
  const std::int64_t camera_timestamp = frame.at("camera_timestamp_ns").get<std::int64_t>();
  require_name(log_id, camera_timestamp);
  const std::string camera_ts = std::to_string(camera_timestamp);
  const fs::path dir = log_out / "egoview";
  const fs::path ego = fs::path("rendered_egoview") / kEgoFolder;
  for (ChangeType variant : kAllVariants) {
    const std::string name(to_string(variant));
    fs::path map = dir / (ts + ".ego_map.png");
    if (variant != ChangeType::NoChange) {
      if (eval_split) continue;
      if (!variant_exists(dir / (ts + "." + name + ".json"), json::json_pointer("/egoview/status"))) continue;
      map = dir / (ts + "." + name + ".ego_map.png");
    }
    files.push_back(
        {map, ego / name / fmt::format("{}_{}_{}_vectormap.jpg", log_id, camera, camera_ts), true});
  }
  files.push_back({dir / (ts + ".ego_sensor.jpg"),
                   fs::path("tbv_dataroot") / log_id / "sensors" / "cameras" / camera / (camera_ts + ".jpg"),
                   false});
}

/// Hard link, else a copy (another file system, or links not supported).
void link_or_copy(const fs::path& source, const fs::path& target) {
  std::error_code ec;
  fs::create_hard_link(source, target, ec);
  if (!ec) return;
  write_file_atomic(target, read_file(source));
}

void write_export_file(const ExportFile& file, const fs::path& root, const ExportOptions& options) {
  const fs::path target = root / file.target;
  std::error_code ec;
  if (!fs::exists(file.source, ec)) fail(file.source.string(), "missing stage output");
  if (!file.encode) return link_or_copy(file.source, target);
  const cv::Mat image = image::read_image(file.source);
  TBV_CHECK(image.channels() == 3, file.source.string(), "expected an RGB image, found {} channels",
            image.channels());
  // RGB in a normal JPEG file: what cv2.imwrite makes of the reference's BGR arrays.
  write_file_atomic(target, image::encode_jpeg(image, options.jpeg_quality));
}

struct LogExport {
  std::vector<ExportFile> files;
  std::size_t frames = 0, bev_maps = 0, ego_maps = 0, camera_images = 0;
};

LogExport plan_log(const fs::path& corpus_out, const std::string& log_id, const std::string& split, bool bev,
                   bool ego) {
  LogExport plan;
  const fs::path log_out = corpus_out / log_id;
  const IngestShard shard = load_ingest_shard(log_out / "ingest");
  const bool eval_split = split == "val" || split == "test";
  for (const ShardFrame& frame : shard.frames) {
    require_name(log_id, frame.timestamp_ns);
    ++plan.frames;
    if (bev) plan_bev_frame(log_out, log_id, frame.timestamp_ns, eval_split, plan.files);
  }
  if (ego) {
    const json frames = read_json(log_out / "egoview" / "frames.json");
    const std::string camera = frames.value("camera", std::string("ring_front_center"));
    for (const json& frame : frames.at("frames"))
      if (frame.value("status", "") == "ok")
        plan_ego_frame(log_out, log_id, camera, frame, eval_split, plan.files);
  }
  for (const ExportFile& f : plan.files) {
    const std::string top = f.target.begin()->string();
    const bool map = f.target.filename().string().ends_with("_vectormap.jpg");
    if (top == "tbv_dataroot") ++plan.camera_images;
    if (map && top == "rendered") ++plan.bev_maps;
    if (map && top == "rendered_egoview") ++plan.ego_maps;
  }
  return plan;
}

/// Writes a log's files into the staging root; on any error removes those written and rethrows.
void write_log(const LogExport& plan, const fs::path& root, const ExportOptions& options) {
  std::vector<fs::path> folders;
  for (const ExportFile& f : plan.files) folders.push_back((root / f.target).parent_path());
  std::sort(folders.begin(), folders.end());
  folders.erase(std::unique(folders.begin(), folders.end()), folders.end());
  for (const fs::path& folder : folders) fs::create_directories(folder);
  try {
    oneapi::tbb::parallel_for(std::size_t{0}, plan.files.size(),
                              [&](std::size_t i) { write_export_file(plan.files[i], root, options); });
  } catch (...) {
    std::error_code ec;
    for (const ExportFile& f : plan.files) fs::remove(root / f.target, ec);
    throw;
  }
}

/// Staging folders of earlier, killed runs: .<name>.export-staging-<pid> beside the export.
fs::path staging_path(const fs::path& export_dir) {
  return export_dir.parent_path() /
         fmt::format(".{}.export-staging-{}", export_dir.filename().string(), getpid());
}

void remove_leftover_staging(const fs::path& export_dir) {
  const std::string prefix = "." + export_dir.filename().string() + ".export-staging-";
  std::error_code ec;
  std::vector<fs::path> leftovers;
  for (const auto& entry : fs::directory_iterator(export_dir.parent_path(), ec))
    if (entry.path().filename().string().rfind(prefix, 0) == 0) leftovers.push_back(entry.path());
  for (const auto& path : leftovers) fs::remove_all(path, ec);
}

/// Puts the staging folder in place of the export: an atomic exchange when an export exists
/// (a reader sees the old or the new one, never a mix), then the old one is removed.
void swap_into_place(const fs::path& staging, const fs::path& export_dir) {
  std::error_code ec;
  if (fs::exists(export_dir, ec)) {
    if (renameat2(AT_FDCWD, staging.c_str(), AT_FDCWD, export_dir.c_str(), RENAME_EXCHANGE) != 0)
      fail(export_dir.string(), "cannot replace the previous export ({})", std::strerror(errno));
    fs::remove_all(staging, ec);
  } else {
    fs::rename(staging, export_dir);
  }
  fsync_directory(export_dir.parent_path());
}

}  // namespace

ExportResult export_corpus(const fs::path& corpus_out, const fs::path& export_dir_in,
                           const ExportOptions& options) {
  const fs::path manifest_path = corpus_out / "manifest.json";
  const json manifest = read_json(manifest_path);
  TBV_CHECK(manifest.contains("logs") && manifest["logs"].is_array(), manifest_path.string(), "no logs list");
  const std::string viewpoint = manifest.value("viewpoint", std::string("both"));
  const bool bev = viewpoint != "egoview", ego = viewpoint != "bev";

  const fs::path export_dir = fs::absolute(export_dir_in).lexically_normal();
  const fs::path clean = export_dir.filename().empty() ? export_dir.parent_path() : export_dir;
  fs::create_directories(clean.parent_path());
  std::error_code ec;
  // The old export is replaced as a whole: never a folder that holds something else.
  if (fs::exists(clean, ec) && !fs::is_empty(clean, ec) && !fs::exists(clean / "export.json", ec))
    throw UsageError(clean.string(),
                     "exists and is not a tbv-export folder (no export.json); choose another --out");
  remove_leftover_staging(clean);
  const fs::path staging = staging_path(clean);
  fs::create_directories(staging);
  if (bev) fs::create_directories(staging / "rendered" / kBevFolder);
  if (ego) fs::create_directories(staging / "rendered_egoview" / kEgoFolder);

  ExportResult result;
  json logs = json::array(), failed = json::array();
  std::map<std::string, std::size_t> logs_per_split;
  for (const json& entry : manifest["logs"]) {
    if (entry.value("status", "") != "ok") continue;
    const std::string log_id = entry.at("log_id").get<std::string>();
    const std::string split = entry.value("split", std::string("train"));
    try {
      require_valid_log_id(log_id);
      require_name(log_id, 315000000000000000);  // the id's own problems, before any frame
      const LogExport plan = plan_log(corpus_out, log_id, split, bev, ego);
      write_log(plan, staging, options);
      logs.push_back({{"log_id", log_id},
                      {"split", split},
                      {"frames", plan.frames},
                      {"bev_maps", plan.bev_maps},
                      {"egoview_maps", plan.ego_maps},
                      {"camera_images", plan.camera_images}});
      ++logs_per_split[split];
      ++result.logs_ok;
      result.frames += plan.frames;
      result.bev_maps += plan.bev_maps;
      result.ego_maps += plan.ego_maps;
      result.camera_images += plan.camera_images;
      spdlog::info("{}: {} frames, {} BEV maps, {} ego-view maps", log_id, plan.frames, plan.bev_maps,
                   plan.ego_maps);
    } catch (const Error& e) {
      ++result.logs_failed;
      const std::string message = e.what();
      failed.push_back({{"log_id", log_id}, {"error", message}});
      spdlog::error("{}: {}", log_id, message);
    }
  }
  result.record = {{"format", "tbvgen.reference_export/1"},
                   {"tool_version", kToolVersion},
                   {"corpus_manifest_sha256", sha256_file(manifest_path)},
                   {"viewpoint", viewpoint},
                   {"jpeg_quality", options.jpeg_quality},
                   {"rendered_dataset_dir", bev ? json(std::string("rendered")) : json(nullptr)},
                   {"rendered_egoview_dir", ego ? json(std::string("rendered_egoview")) : json(nullptr)},
                   {"tbv_dataroot", ego ? json(std::string("tbv_dataroot")) : json(nullptr)},
                   {"logs", logs},
                   {"failed_logs", failed},
                   {"counts",
                    {{"logs_ok", result.logs_ok},
                     {"logs_failed", result.logs_failed},
                     {"logs_per_split", logs_per_split},
                     {"frames", result.frames},
                     {"bev_maps", result.bev_maps},
                     {"egoview_maps", result.ego_maps},
                     {"camera_images", result.camera_images}}}};
  write_file_atomic(staging / "export.json", result.record.dump(2) + "\n");
  swap_into_place(staging, clean);
  return result;
}

int run_export_main(int argc, char** argv) {
  ToolCli cli(
      {"tbv-export",
       "Exports a corpus (OUT of make corpus) to the file layout the TbV reference's loaders read: "
       "EXPORT/rendered/<one BEV folder>/ (orthoimages and JPEG maps per variant), "
       "EXPORT/rendered_egoview/<one ego-view folder>/ and EXPORT/tbv_dataroot/<log>/sensors/cameras/ "
       "(the front-camera images, hard links). Logs are the manifest's ok logs; val/test logs export "
       "no_change maps only. docs/stages/export.md.",
       {"export"},
       /*threads=*/true});
  std::string export_dir, corpus_out;
  cli.app()
      .add_option("--out", export_dir, "Export folder EXPORT (replaced as a whole; built beside it first)")
      ->required();
  cli.app()
      .add_option("corpus", corpus_out,
                  "Corpus output root OUT (holding manifest.json and OUT/<log_id>/<stage>/)")
      ->required();
  cli.app().footer(
      "Exit status: 0 when every ok log of the corpus was exported, 1 when some logs could not be (listed "
      "in EXPORT/export.json with their error) or nothing can be exported, 2 on usage errors, 3 when the "
      "export cannot be written.");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    ExportOptions options;
    options.jpeg_quality = cli.config().option<int>("export.jpeg_quality");
    const auto start = std::chrono::steady_clock::now();
    const ExportResult r = export_corpus(corpus_out, export_dir, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf(
        "logs: %zu exported, %zu failed; frames: %zu; BEV maps: %zu; ego-view maps: %zu; camera images: "
        "%zu\n",
        r.logs_ok, r.logs_failed, r.frames, r.bev_maps, r.ego_maps, r.camera_images);
    for (const auto& f : r.record["failed_logs"])
      std::printf("  FAILED %s: %s\n", f["log_id"].get<std::string>().c_str(),
                  f["error"].get<std::string>().c_str());
    spdlog::info("export written to {} in {:.1f} s", export_dir, seconds);
    return r.logs_failed == 0 ? kExitOk : kExitInputFailed;
  });
}

}  // namespace tbv
