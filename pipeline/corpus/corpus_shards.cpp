#include "corpus/corpus_shards.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <map>
#include <optional>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "core/manifest.h"
#include "core/stage_outputs.h"
#include "formats/tar_writer.h"
#include "log/ingest_shard.h"
#include "map/change_type.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

ShardOptions ShardOptions::from_config(const Config& config) {
  ShardOptions options;
  options.max_bytes_per_shard = config.option<std::uint64_t>("shard.max_bytes_per_shard");
  options.viewpoint = viewpoint_of(config);
  options.splits = SplitPolicy::from_config(config);
  options.eval_splits_only_no_change = config.option<bool>("shard.eval_splits_only_no_change");
  TBV_CHECK(options.max_bytes_per_shard > 0, config.origin(), "shard.max_bytes_per_shard must be positive");
  return options;
}

std::vector<std::string> ShardOptions::required_stages() const {
  std::vector<std::string> stages = {"ingest"};
  if (includes_bev(viewpoint)) stages.insert(stages.end(), {"groundmesh", "ortho", "rasterize", "perturb"});
  if (includes_egoview(viewpoint)) stages.push_back("egoview");
  return stages;
}

std::string shard_file_name(const std::string& log_id, std::size_t index) {
  return fmt::format("{}-{:03d}.tar", log_id, index);
}

bool is_shard_of_log(const std::string& file_name, const std::string& log_id) {
  const std::string prefix = log_id + "-", suffix = ".tar";
  if (file_name.size() < prefix.size() + 3 + suffix.size() || file_name.rfind(prefix, 0) != 0 ||
      file_name.compare(file_name.size() - suffix.size(), suffix.size(), suffix) != 0)
    return false;
  const std::string index = file_name.substr(prefix.size(), file_name.size() - prefix.size() - suffix.size());
  return std::all_of(index.begin(), index.end(), [](char c) { return c >= '0' && c <= '9'; });
}

fs::path log_shard_record_path(const fs::path& out_root, const std::string& log_id) {
  return out_root / log_id / "shard" / "shards.json";
}

namespace {

/// One member of a sample: its name suffix and the file it comes from.
struct Member {
  std::string suffix;  // ".sensor.jpg", ".map.no_change.png"
  fs::path file;
  std::uint64_t bytes = 0;
};

/// One WebDataset sample: a frame in one view, with the maps of every variant it carries.
struct Sample {
  std::string key;   // <log_id>/<ts>__bev or <log_id>/<ts>__ego
  std::string view;  // "bev" / "egoview"
  std::vector<Member> members;
  std::string json_text;
  std::uint64_t tar_bytes() const {
    std::uint64_t total = TarWriter::member_size(json_text.size());
    for (const auto& m : members) total += TarWriter::member_size(m.bytes);
    return total;
  }
};

/// Per-log counts of one view.
struct ViewStats {
  std::size_t frames = 0;    // frames the view covers = its samples
  std::size_t examples = 0;  // (frame, variant) pairs in the shards
  std::map<std::string, std::size_t> examples_per_variant;
  std::map<std::string, std::size_t> yields;  // frames where the variant exists
  std::map<std::string, std::size_t> frames_per_real_change_category;

  json to_json() const {
    return {{"frames", frames},
            {"samples", frames},
            {"examples", examples},
            {"examples_per_variant", examples_per_variant},
            {"frames_per_real_change_category", frames_per_real_change_category},
            {"yields", yields}};
  }
};

struct LogSamples {
  std::vector<Sample> samples;
  std::size_t frames = 0;
  std::map<std::string, ViewStats> views;  // "bev" / "egoview"
  json stage_records = json::object();
  std::vector<FileDigest> inputs;
  json bad_images = json::object();  // the log entry's "bad_images" (bad_images_entry)
};

json pose_json(const QuatPose& p) {
  return {{"qw", p.qw},   {"qx", p.qx},   {"qy", p.qy},  {"qz", p.qz},
          {"tx_m", p.tx}, {"ty_m", p.ty}, {"tz_m", p.tz}};
}

std::optional<json> read_json_if_exists(const fs::path& path) {
  std::error_code ec;
  if (!fs::exists(path, ec)) return std::nullopt;
  try {
    return json::parse(read_file(path));
  } catch (const json::exception& e) {
    fail(path.string(), "malformed JSON: {}", e.what());
  }
}

/// A sample member from a stage output; the member's extension is the file's own.
Member member(const std::string& name, const fs::path& file) {
  std::error_code ec;
  const auto bytes = fs::file_size(file, ec);
  if (ec) fail(file.string(), "missing stage output");
  return {"." + name + file.extension().string(), file, bytes};
}

/// Real-change labels of a view (rasterize/labels.json or egoview/labels.json), keyed by frame
/// timestamp; each entry carries the flattened verdict (is_match, category, class_index).
std::map<std::int64_t, json> load_frame_labels(const fs::path& stage_dir) {
  std::map<std::int64_t, json> labels;
  const auto doc = read_json_if_exists(stage_dir / "labels.json");
  if (!doc) return labels;
  const json& frames = doc->is_object() && doc->contains("frames") ? (*doc)["frames"] : *doc;
  for (const auto& frame : frames) labels[frame.at("timestamp_ns").get<std::int64_t>()] = frame;
  return labels;
}

/// egoview/frames.json by frame timestamp.
std::map<std::int64_t, json> load_ego_frames(const fs::path& egoview_dir) {
  const fs::path path = egoview_dir / "frames.json";
  const auto doc = read_json_if_exists(path);
  TBV_CHECK(doc && doc->contains("frames"), path.string(), "missing or without a frames list");
  std::map<std::int64_t, json> frames;
  for (const auto& frame : (*doc)["frames"]) frames[frame.at("timestamp_ns").get<std::int64_t>()] = frame;
  return frames;
}

/// Where one view keeps a frame's files.
struct ViewFiles {
  std::string view;                   // "bev" / "egoview"
  std::string key_suffix;             // "__bev" / "__ego"
  std::vector<Member> images;         // the frame's sensor image (and valid mask): stored once
  fs::path positive_map;              // the no_change map
  fs::path negative_dir;              // <ts>.<variant>.json sidecars and their map files
  std::string negative_map_suffix;    // ".map.png" / ".ego_map.png"
  json::json_pointer sidecar_status;  // where a negative's sidecar says "ok"
  json extra = json::object();        // more keys of the sample's JSON
};

/// BEV: the orthoimage and its valid mask with the rasterized map and the perturb negatives.
/// The orthoimage is the file tbv-ortho wrote (jpg or png after ortho.output_format, found in its
/// record: core/stage_outputs.h), and its member keeps that extension.
ViewFiles bev_files(const fs::path& out, const std::string& ts, const StageOutputs& ortho) {
  const std::int64_t timestamp_ns = std::stoll(ts);
  return {"bev",
          "__bev",
          {member("sensor", ortho.frame_file(timestamp_ns, "sensor")),
           member("valid", ortho.frame_file(timestamp_ns, "valid"))},
          out / "rasterize" / (ts + ".map.png"),
          out / "perturb",
          ".map.png",
          json::json_pointer("/status")};
}

/// Ego-view: the front camera's JPEG with the ego maps; negatives passed the ego-view gate.
ViewFiles ego_files(const fs::path& out, const std::string& ts, const json& ego_frame) {
  const fs::path dir = out / "egoview";
  return {"egoview",
          "__ego",
          {member("sensor", dir / (ts + ".ego_sensor.jpg"))},
          dir / (ts + ".ego_map.png"),
          dir,
          ".ego_map.png",
          json::json_pointer("/egoview/status"),
          {{"camera_timestamp_ns", ego_frame.at("camera_timestamp_ns")}}};
}

/// What every sample of a log shares.
struct LogContext {
  std::string log_id;
  std::string split;
  fs::path out_dir;
  bool keep_only_no_change;  // an evaluation split under eval_splits_only_no_change
};

/// The sample of one frame in one view: its images once, the map of every variant that exists
/// (the negative's sidecar says ok) and, in the JSON, each variant's label and sidecar in class
/// order. A real-change label makes no_change's is_match the label's verdict.
void add_view_sample(LogSamples& result, const LogContext& log, const ShardFrame& frame, const ViewFiles& v,
                     const std::map<std::int64_t, json>& labels) {
  const std::string ts = std::to_string(frame.timestamp_ns);
  ViewStats& stats = result.views[v.view];
  ++stats.frames;
  Sample sample;
  sample.key = log.log_id + "/" + ts + v.key_suffix;
  sample.view = v.view;
  sample.members = v.images;
  json meta = {
      {"key", sample.key},   {"log_id", log.log_id}, {"timestamp_ns", frame.timestamp_ns},
      {"viewpoint", v.view}, {"split", log.split},   {"pose_city_SE3_ego", pose_json(frame.city_SE3_ego)}};
  meta.update(v.extra);
  json variants = json::array();
  for (ChangeType variant : kAllVariants) {
    const std::string name(to_string(variant));
    json entry = {{"variant", name}, {"class_index", class_index(variant)}, {"is_match", false}};
    fs::path map_file = v.positive_map;
    if (variant == ChangeType::NoChange) {
      entry["is_match"] = true;
      if (const auto it = labels.find(frame.timestamp_ns); it != labels.end()) {
        meta["real_change_label"] = it->second;
        if (it->second.contains("is_match")) entry["is_match"] = it->second["is_match"];
        ++stats.frames_per_real_change_category[it->second.value("category", "none")];
      }
    } else {
      const auto sidecar = read_json_if_exists(v.negative_dir / (ts + "." + name + ".json"));
      if (!sidecar || sidecar->value(v.sidecar_status, std::string()) != "ok") continue;
      map_file = v.negative_dir / (ts + "." + name + v.negative_map_suffix);
      entry["sidecar"] = *sidecar;
    }
    ++stats.yields[name];
    if (log.keep_only_no_change && variant != ChangeType::NoChange) continue;
    sample.members.push_back(member("map." + name, map_file));
    variants.push_back(std::move(entry));
    ++stats.examples;
    ++stats.examples_per_variant[name];
  }
  meta["variants"] = std::move(variants);
  sample.json_text = meta.dump(2) + "\n";
  result.samples.push_back(std::move(sample));
}

}  // namespace

json bad_images_entry(const std::vector<std::pair<std::string, json>>& stage_summaries) {
  std::size_t skipped = 0;
  json stages = json::object();
  for (const auto& [stage, summary] : stage_summaries) {
    if (!summary.is_object() || !summary.contains("images_bad")) continue;
    const std::size_t images = summary.at("images_bad").get<std::size_t>();
    json listed = json::array();
    if (const auto it = summary.find("bad_images"); it != summary.end() && it->is_array())
      for (const auto& image : *it) {
        if (listed.size() == kBadImagesListedPerStage) break;
        listed.push_back({{"path", image.value("path", "")}, {"error", image.value("error", "")}});
      }
    skipped += images;
    stages[stage] = {{"images", images}, {"listed", std::move(listed)}};
  }
  return {{"skipped", skipped}, {"stages", std::move(stages)}};
}

namespace {

/// Every sample of the log, in (timestamp, view) order; throws when the log cannot enter the
/// corpus.
LogSamples collect_log_samples(const LogContext& log, const ShardOptions& options) {
  LogSamples result;
  std::vector<std::pair<std::string, json>> image_summaries;  // the stages that read camera images
  for (const auto& stage : options.required_stages()) {
    const fs::path dir = log.out_dir / stage;
    const StageRecord stage_record = require_ok_record(dir);
    if (stage == "ortho" || stage == "egoview") image_summaries.emplace_back(stage, stage_record.summary);
    FileDigest digest = digest_file(record_path(dir), log.out_dir);
    result.stage_records[stage] = digest.sha256;
    result.inputs.push_back(std::move(digest));
  }
  result.bad_images = bad_images_entry(image_summaries);
  const IngestShard shard = load_ingest_shard(log.out_dir / "ingest");
  const bool bev = includes_bev(options.viewpoint), ego = includes_egoview(options.viewpoint);
  const auto bev_labels = bev ? load_frame_labels(log.out_dir / "rasterize") : std::map<std::int64_t, json>{};
  const auto ego_labels = ego ? load_frame_labels(log.out_dir / "egoview") : std::map<std::int64_t, json>{};
  const auto ego_frames = ego ? load_ego_frames(log.out_dir / "egoview") : std::map<std::int64_t, json>{};
  const std::optional<StageOutputs> ortho =
      bev ? std::optional<StageOutputs>(log.out_dir / "ortho") : std::nullopt;
  for (const ShardFrame& frame : shard.frames) {
    ++result.frames;
    const std::string ts = std::to_string(frame.timestamp_ns);
    if (bev) add_view_sample(result, log, frame, bev_files(log.out_dir, ts, *ortho), bev_labels);
    if (ego) {
      const auto it = ego_frames.find(frame.timestamp_ns);
      TBV_CHECK(it != ego_frames.end(), (log.out_dir / "egoview" / "frames.json").string(),
                "frame {} is missing", frame.timestamp_ns);
      // A frame the egoview stage did not render (its status is not ok) has no ego-view sample.
      if (it->second.value("status", "") == "ok")
        add_view_sample(result, log, frame, ego_files(log.out_dir, ts, it->second), ego_labels);
    }
  }
  return result;
}

/// Tar members of a sample, sorted by name (WebDataset groups consecutive members by key).
std::vector<std::pair<std::string, const Member*>> sorted_members(const Sample& sample) {
  std::vector<std::pair<std::string, const Member*>> members;
  members.emplace_back(sample.key + ".json", nullptr);
  for (const auto& m : sample.members) members.emplace_back(sample.key + m.suffix, &m);
  std::sort(members.begin(), members.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  return members;
}

/// Groups samples into shards by the byte limit, in order (a sample is never split).
std::vector<std::vector<const Sample*>> plan_shards(const std::vector<Sample>& samples,
                                                    std::uint64_t max_bytes) {
  std::vector<std::vector<const Sample*>> shards;
  std::uint64_t bytes = 0;
  for (const Sample& sample : samples) {
    const std::uint64_t size = sample.tar_bytes();
    if (shards.empty() || (!shards.back().empty() && bytes + size > max_bytes)) {
      shards.emplace_back();
      bytes = 0;
    }
    shards.back().push_back(&sample);
    bytes += size;
  }
  return shards;
}

/// Changes to OUT/shards/ go through here: the first one removes the corpus manifest, so no
/// manifest ever lists a shard that is being replaced or deleted.
class ShardDirectory {
 public:
  ShardDirectory(fs::path out_root, std::string log_id)
      : out_root_(std::move(out_root)), dir_(out_root_ / "shards"), log_id_(std::move(log_id)) {}

  const fs::path& dir() const { return dir_; }

  void before_change() {
    if (manifest_removed_) return;
    std::error_code ec;
    fs::remove(out_root_ / "manifest.json", ec);
    fsync_directory(out_root_);
    manifest_removed_ = true;
  }

  /// This log's shards, and the temporary files a killed run of this log left.
  std::vector<fs::path> own_files(bool temporaries) const {
    std::vector<fs::path> files;
    std::error_code ec;
    if (!fs::is_directory(dir_, ec)) return files;
    for (const auto& entry : fs::directory_iterator(dir_)) {
      const std::string name = entry.path().filename().string();
      const auto tmp = name.find(".tmp-");
      const bool own_temporary = name.size() > 1 && name[0] == '.' && tmp != std::string::npos &&
                                 is_shard_of_log(name.substr(1, tmp - 1), log_id_);
      if (temporaries ? own_temporary : is_shard_of_log(name, log_id_)) files.push_back(entry.path());
    }
    std::sort(files.begin(), files.end());
    return files;
  }

  /// Removes this log's shards not in `keep` (all of them when `keep` is empty).
  std::size_t remove_shards_except(const std::vector<std::string>& keep) {
    std::size_t removed = 0;
    for (const auto& path : own_files(false)) {
      if (std::find(keep.begin(), keep.end(), path.filename().string()) != keep.end()) continue;
      before_change();
      std::error_code ec;
      fs::remove(path, ec);
      ++removed;
    }
    return removed;
  }

  void remove_temporaries() const {
    std::error_code ec;
    for (const auto& path : own_files(true)) fs::remove(path, ec);
  }

 private:
  fs::path out_root_, dir_;
  std::string log_id_;
  bool manifest_removed_ = false;
};

/// Writes one shard, or leaves the file already there when it has exactly these bytes.
json write_one_shard(ShardDirectory& shards, const std::string& log_id, const std::string& name,
                     const std::vector<const Sample*>& samples, bool& written) {
  const fs::path path = shards.dir() / name;
  TarWriter tar(path);
  for (const Sample* sample : samples)
    for (const auto& [member_name, m] : sorted_members(*sample))
      tar.add(member_name,
              m == nullptr ? std::string_view(sample->json_text) : std::string_view(read_file(m->file)));
  const std::string sha256 = tar.end_archive();
  const std::uint64_t bytes = tar.bytes_written();
  std::error_code ec;
  const bool unchanged =
      fs::is_regular_file(path, ec) && fs::file_size(path, ec) == bytes && sha256_file(path) == sha256;
  written = !unchanged;
  if (written) {
    shards.before_change();
    tar.commit();
  }  // else the temporary file goes with `tar`
  return {
      {"name", name}, {"sha256", sha256}, {"bytes", bytes}, {"samples", samples.size()}, {"log_id", log_id}};
}

}  // namespace

LogShardsResult write_log_shards(const StageContext& context, const ShardOptions& options) {
  const SplitDecision split = resolve_split(options.splits, context.log_id, context.log_dir);
  const LogContext log{context.log_id, split.split, context.out_root / context.log_id, false};
  ShardDirectory shard_dir(context.out_root, context.log_id);
  shard_dir.remove_temporaries();
  LogSamples samples;
  try {
    if (!split.error.empty()) throw Error(context.log_dir.string(), split.error);
    LogContext with_filter = log;
    with_filter.keep_only_no_change =
        options.eval_splits_only_no_change && (log.split == "val" || log.split == "test");
    samples = collect_log_samples(with_filter, options);
  } catch (const Error&) {
    shard_dir.remove_shards_except({});  // a failed log has no shards
    throw;
  }

  fs::create_directories(shard_dir.dir());
  json shards = json::array();
  std::vector<std::string> names;
  std::size_t written = 0;
  const auto plan = plan_shards(samples.samples, options.max_bytes_per_shard);
  for (std::size_t i = 0; i < plan.size(); ++i) {
    names.push_back(shard_file_name(log.log_id, i));
    bool was_written = false;
    shards.push_back(write_one_shard(shard_dir, log.log_id, names.back(), plan[i], was_written));
    written += was_written ? 1 : 0;
  }
  const std::size_t removed = shard_dir.remove_shards_except(names);

  std::size_t examples = 0;
  json views = json::object();
  for (const auto& [view, stats] : samples.views) {
    examples += stats.examples;
    views[view] = stats.to_json();
  }
  json log_entry = {{"log_id", log.log_id},
                    {"status", "ok"},
                    {"split", log.split},
                    {"frames", samples.frames},
                    {"samples", samples.samples.size()},
                    {"examples", examples},
                    {"shards", names},
                    {"bad_images", samples.bad_images},
                    {"stage_records", samples.stage_records}};
  log_entry.update(split.manifest_fields(options.splits));
  json record = {
      {"format", "tbvgen.log_shards/1"}, {"log", std::move(log_entry)}, {"shards", shards}, {"views", views}};
  return {std::move(record), std::move(samples.inputs), written, removed};
}

std::string ShardStage::description() const {
  return "Packs one log's frames into its own WebDataset tar shards OUT/shards/<log_id>-NNN.tar (one sample "
         "per "
         "frame and view, holding the sensor image once and the map of every variant) and writes the log's "
         "shard record OUT/<log_id>/shard/shards.json, which tbv-manifest merges into the corpus manifest. A "
         "shard whose bytes would not change is left untouched. A log whose stages did not all succeed gets "
         "a "
         "failed record and no shards.";
}

// The split list's content is part of the key: a changed list re-packs the logs.
std::string ShardStage::config_hash(const Config& config) const {
  const std::string list = config.option<std::string>("splits.official_list");
  std::error_code ec;
  const fs::path list_path = resolve_config_file(config, list);
  const std::string list_hash = !list.empty() && fs::exists(list_path, ec) ? sha256_file(list_path) : "none";
  return sha256_hex(config.hash_of(config_sections()) + "\nsplit_list " + list_hash);
}

StageOutcome ShardStage::run(const StageContext& context) {
  const ShardOptions options = ShardOptions::from_config(context.config);
  LogShardsResult result = write_log_shards(context, options);
  const json& record = result.record;
  write_file_atomic(context.staging_dir / "shards.json", record.dump(2) + "\n");

  StageOutcome outcome;
  outcome.inputs = std::move(result.inputs);
  const std::size_t written = result.shards_written, removed = result.shards_removed;
  const json& log = record["log"];
  outcome.summary = {{"frames", log["frames"]},
                     {"samples", log["samples"]},
                     {"examples", log["examples"]},
                     {"shards", record["shards"].size()}};
  outcome.summary_line =
      fmt::format("{} frames, {} samples, {} examples, {} shard(s): {} written, {} unchanged{}",
                  log["frames"].get<std::size_t>(), log["samples"].get<std::size_t>(),
                  log["examples"].get<std::size_t>(), record["shards"].size(), written,
                  record["shards"].size() - written, removed ? fmt::format(", {} removed", removed) : "");
  return outcome;
}

}  // namespace tbv
