#include "corpus/corpus_shards.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>

#include "core/error.h"
#include "core/files.h"
#include "core/hash.h"
#include "core/log_id.h"
#include "core/logging.h"
#include "core/manifest.h"
#include "core/stage_runner.h"
#include "core/version.h"
#include "formats/tar_writer.h"
#include "log/ingest_shard.h"
#include "map/change_type.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

ShardOptions ShardOptions::from_config(const Config& config) {
  ShardOptions options;
  options.prefix = config.get_or<std::string>("shard.prefix", options.prefix);
  options.max_samples_per_shard =
      config.get_or<std::size_t>("shard.max_samples_per_shard", options.max_samples_per_shard);
  options.max_bytes_per_shard =
      config.get_or<std::uint64_t>("shard.max_bytes_per_shard", options.max_bytes_per_shard);
  options.viewpoint = viewpoint_of(config);
  options.default_split = config.get_or<std::string>("shard.default_split", options.default_split);
  options.eval_splits_only_no_change =
      config.get_or<bool>("shard.eval_splits_only_no_change", options.eval_splits_only_no_change);
  TBV_CHECK(options.max_samples_per_shard > 0, config.origin(),
            "shard.max_samples_per_shard must be positive");
  TBV_CHECK(!options.prefix.empty() && is_valid_log_id(options.prefix), config.origin(),
            "shard.prefix must be a plain file-name prefix");
  return options;
}

std::vector<std::string> ShardOptions::required_stages() const {
  std::vector<std::string> stages = {"ingest"};
  if (includes_bev(viewpoint)) stages.insert(stages.end(), {"groundmesh", "ortho", "rasterize", "perturb"});
  if (includes_egoview(viewpoint)) stages.push_back("egoview");
  return stages;
}

std::string split_of_log_dir(const fs::path& log_dir, const std::string& fallback) {
  fs::path dir = log_dir;
  if (dir.filename().empty()) dir = dir.parent_path();
  const std::string parent = dir.parent_path().filename().string();
  return (parent == "train" || parent == "val" || parent == "test") ? parent : fallback;
}

namespace {

/// One member of a sample: its name suffix and the file it comes from.
struct Member {
  std::string suffix;  // ".sensor.jpg"
  fs::path file;
  std::uint64_t bytes = 0;
};

struct Sample {
  std::string key;  // <log_id>/<ts>__<variant>
  std::vector<Member> members;
  std::string json_text;
  std::string split;
  std::string view;  // "bev" or "egoview"
  ChangeType variant = ChangeType::NoChange;
  bool has_real_change_label = false;
  std::string real_change_category;
  std::uint64_t tar_bytes() const {
    std::uint64_t total = TarWriter::member_size(json_text.size());
    for (const auto& m : members) total += TarWriter::member_size(m.bytes);
    return total;
  }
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

Member member(const std::string& suffix, const fs::path& file) {
  std::error_code ec;
  const auto bytes = fs::file_size(file, ec);
  if (ec) fail(file.string(), "missing stage output");
  return {suffix, file, bytes};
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

/// Yields of one view: frames it covers and, per variant, frames where the variant exists.
struct ViewYields {
  std::size_t frames = 0;
  std::map<std::string, std::size_t> variants;
};

struct LogSamples {
  std::vector<Sample> samples;
  std::size_t frames = 0;
  std::map<std::string, ViewYields> yields;  // "bev" / "egoview"
  json stage_records = json::object();
};

/// What the BEV and ego-view samples of a frame share.
struct FrameContext {
  const CorpusLog& log;
  const ShardFrame& frame;
  bool eval_split;
};

json base_sample_json(const FrameContext& f, ChangeType variant, std::string_view view) {
  return {{"log_id", f.log.log_id},
          {"timestamp_ns", f.frame.timestamp_ns},
          {"viewpoint", view},
          {"variant", to_string(variant)},
          {"class_index", class_index(variant)},
          {"split", f.log.split},
          {"pose_city_SE3_ego", pose_json(f.frame.city_SE3_ego)},
          {"is_match", variant == ChangeType::NoChange}};
}

/// A real-change label makes the no_change sample's is_match the label's verdict.
void attach_label(json& sample_json, const std::map<std::int64_t, json>& labels, std::int64_t ts) {
  const auto it = labels.find(ts);
  if (it == labels.end()) return;
  sample_json["real_change_label"] = it->second;
  if (it->second.contains("is_match")) sample_json["is_match"] = it->second["is_match"];
}

/// Counts the variant in the yields and adds the sample unless the split keeps only no_change.
void add_sample(LogSamples& result, const FrameContext& f, ChangeType variant, const std::string& key_suffix,
                std::vector<Member> members, json sample_json, const ShardOptions& options) {
  const std::string view = sample_json["viewpoint"];
  ++result.yields[view].variants[std::string(to_string(variant))];
  if (f.eval_split && options.eval_splits_only_no_change && variant != ChangeType::NoChange) return;
  Sample sample;
  sample.key = f.log.log_id + "/" + std::to_string(f.frame.timestamp_ns) + key_suffix;
  sample.split = f.log.split;
  sample.view = view;
  sample.variant = variant;
  sample.members = std::move(members);
  if (sample_json.contains("real_change_label")) {
    sample.has_real_change_label = true;
    sample.real_change_category = sample_json["real_change_label"].value("category", "none");
  }
  sample_json["key"] = sample.key;
  sample.json_text = sample_json.dump(2) + "\n";
  result.samples.push_back(std::move(sample));
}

/// Where one view keeps a frame's files, and what its samples carry.
struct ViewFiles {
  std::string view;                   // "bev" / "egoview"
  std::string key_infix;              // between the timestamp and the variant in a sample key
  std::vector<Member> shared;         // the frame's image members, in every sample of the view
  fs::path positive_map;              // the no_change map
  fs::path negative_dir;              // <ts>.<variant>.json sidecars and their map files
  std::string map_suffix;             // member suffix and file suffix of a map
  json::json_pointer sidecar_status;  // where a negative's sidecar says "ok"
  json extra = json::object();        // more keys for every sample's JSON
};

/// The samples of a frame in one view: the positive map with the real-change label, and each
/// negative whose sidecar says ok.
void add_view_samples(LogSamples& result, const FrameContext& f, const ViewFiles& v,
                      const std::map<std::int64_t, json>& labels, const ShardOptions& options) {
  const std::string ts = std::to_string(f.frame.timestamp_ns);
  ++result.yields[v.view].frames;
  for (ChangeType variant : kAllVariants) {
    const std::string name(to_string(variant));
    json sample_json = base_sample_json(f, variant, v.view);
    sample_json.update(v.extra);
    fs::path map_file = v.positive_map;
    if (variant == ChangeType::NoChange) {
      attach_label(sample_json, labels, f.frame.timestamp_ns);
    } else {
      const auto sidecar = read_json_if_exists(v.negative_dir / (ts + "." + name + ".json"));
      if (!sidecar || sidecar->value(v.sidecar_status, std::string()) != "ok") continue;
      map_file = v.negative_dir / (ts + "." + name + v.map_suffix);
      sample_json["sidecar"] = *sidecar;
    }
    std::vector<Member> members = v.shared;
    members.push_back(member(v.map_suffix, map_file));
    add_sample(result, f, variant, v.key_infix + name, std::move(members), std::move(sample_json), options);
  }
}

/// BEV: the orthoimage and its valid mask with the rasterized map and the perturb negatives.
ViewFiles bev_files(const FrameContext& f) {
  const fs::path& out = f.log.out_dir;
  const std::string ts = std::to_string(f.frame.timestamp_ns);
  return {"bev",
          "__",
          {member(".sensor.jpg", out / "ortho" / (ts + ".sensor.jpg")),
           member(".valid.png", out / "ortho" / (ts + ".valid.png"))},
          out / "rasterize" / (ts + ".map.png"),
          out / "perturb",
          ".map.png",
          json::json_pointer("/status")};
}

/// Ego-view: the camera image with the ego maps; negatives passed the ego-view gate.
ViewFiles ego_files(const FrameContext& f, const json& ego_frame) {
  const fs::path dir = f.log.out_dir / "egoview";
  const std::string ts = std::to_string(f.frame.timestamp_ns);
  return {"egoview",
          "__ego__",
          {member(".ego_sensor.jpg", dir / (ts + ".ego_sensor.jpg"))},
          dir / (ts + ".ego_map.png"),
          dir,
          ".ego_map.png",
          json::json_pointer("/egoview/status"),
          {{"camera_timestamp_ns", ego_frame.at("camera_timestamp_ns")}}};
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

LogSamples collect_log_samples(const CorpusLog& log, const ShardOptions& options) {
  LogSamples result;
  for (const auto& stage : options.required_stages()) {
    const StageRecord record = require_ok_record(log.out_dir / stage);
    result.stage_records[stage] = sha256_file(record_path(log.out_dir / stage));
  }
  const IngestShard shard = load_ingest_shard(log.out_dir / "ingest");
  const bool bev = includes_bev(options.viewpoint), ego = includes_egoview(options.viewpoint);
  const auto bev_labels = bev ? load_frame_labels(log.out_dir / "rasterize") : std::map<std::int64_t, json>{};
  const auto ego_labels = ego ? load_frame_labels(log.out_dir / "egoview") : std::map<std::int64_t, json>{};
  const auto ego_frames = ego ? load_ego_frames(log.out_dir / "egoview") : std::map<std::int64_t, json>{};
  const bool eval_split = log.split == "val" || log.split == "test";
  for (const ShardFrame& frame : shard.frames) {
    ++result.frames;
    const FrameContext f{log, frame, eval_split};
    if (bev) add_view_samples(result, f, bev_files(f), bev_labels, options);
    if (ego) {
      const auto it = ego_frames.find(frame.timestamp_ns);
      TBV_CHECK(it != ego_frames.end(), (log.out_dir / "egoview" / "frames.json").string(),
                "frame {} is missing", frame.timestamp_ns);
      // A frame the egoview stage did not render (its status is not ok) has no ego-view samples.
      if (it->second.value("status", "") == "ok")
        add_view_samples(result, f, ego_files(f, it->second), ego_labels, options);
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

json write_one_shard(const fs::path& path, const std::vector<const Sample*>& samples) {
  TarWriter tar(path);
  for (const Sample* sample : samples)
    for (const auto& [name, m] : sorted_members(*sample))
      tar.add(name,
              m == nullptr ? std::string_view(sample->json_text) : std::string_view(read_file(m->file)));
  tar.finish();
  return {{"name", path.filename().string()},
          {"sha256", sha256_file(path)},
          {"bytes", fs::file_size(path)},
          {"samples", samples.size()}};
}

/// Groups samples into shards by count and byte limits, in order.
std::vector<std::vector<const Sample*>> plan_shards(const std::vector<Sample>& samples,
                                                    const ShardOptions& options) {
  std::vector<std::vector<const Sample*>> shards;
  std::uint64_t bytes = 0;
  for (const Sample& sample : samples) {
    const std::uint64_t size = sample.tar_bytes();
    if (shards.empty() || shards.back().size() >= options.max_samples_per_shard ||
        (!shards.back().empty() && bytes + size > options.max_bytes_per_shard)) {
      shards.emplace_back();
      bytes = 0;
    }
    shards.back().push_back(&sample);
    bytes += size;
  }
  return shards;
}

void remove_stale_shards(const fs::path& shard_dir, const json& listed) {
  std::vector<std::string> keep;
  for (const auto& s : listed) keep.push_back(s["name"].get<std::string>());
  std::error_code ec;
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(shard_dir)) {
    const std::string name = entry.path().filename().string();
    const bool temporary = name.rfind(".", 0) == 0 && name.find(".tmp-") != std::string::npos;
    if (temporary ||
        (entry.path().extension() == ".tar" && std::find(keep.begin(), keep.end(), name) == keep.end()))
      stale.push_back(entry.path());
  }
  for (const auto& path : stale) fs::remove(path, ec);
}

/// Corpus-wide counts and yields of one view.
struct ViewTotals {
  std::size_t frames = 0, samples = 0;
  std::map<std::string, std::size_t> samples_per_variant, frames_per_real_change_category, examples;
  json per_log = json::object();

  void add_log(const std::string& log_id, const ViewYields& yields) {
    frames += yields.frames;
    for (const auto& [variant, n] : yields.variants) examples[variant] += n;
    per_log[log_id] = {{"frames", yields.frames}, {"variants", yields.variants}};
  }
  void add_sample(const Sample& s) {
    ++samples;
    ++samples_per_variant[std::string(to_string(s.variant))];
    if (s.has_real_change_label) ++frames_per_real_change_category[s.real_change_category];
  }
  json counts_json() const {
    return {{"frames", frames},
            {"samples", samples},
            {"samples_per_variant", samples_per_variant},
            {"frames_per_real_change_category", frames_per_real_change_category}};
  }
  json yields_json() const {
    json corpus = json::object();
    for (const auto& [variant, n] : examples)
      corpus[variant] = {
          {"examples", n},
          {"share_of_frames", frames ? static_cast<double>(n) / static_cast<double>(frames) : 0.0}};
    return {{"frames", frames}, {"corpus", corpus}, {"per_log", per_log}};
  }
};

}  // namespace

CorpusResult write_corpus(const std::vector<CorpusLog>& input_logs, const fs::path& out_root,
                          const ShardOptions& options, const std::string& config_hash) {
  std::vector<CorpusLog> logs = input_logs;
  std::sort(logs.begin(), logs.end(), [](const auto& a, const auto& b) { return a.log_id < b.log_id; });

  CorpusResult result;
  json log_entries = json::array(), failed = json::array();
  std::vector<Sample> samples;
  std::map<std::string, std::size_t> frames_per_split, samples_per_split;
  std::map<std::string, ViewTotals> views;
  for (const auto& log : logs) {
    try {
      LogSamples log_samples = collect_log_samples(log, options);
      result.frames += log_samples.frames;
      frames_per_split[log.split] += log_samples.frames;
      for (const auto& [view, yields] : log_samples.yields) views[view].add_log(log.log_id, yields);
      for (const auto& s : log_samples.samples) {
        ++samples_per_split[s.split];
        views[s.view].add_sample(s);
      }
      log_entries.push_back({{"log_id", log.log_id},
                             {"status", "ok"},
                             {"split", log.split},
                             {"frames", log_samples.frames},
                             {"samples", log_samples.samples.size()},
                             {"stage_records", log_samples.stage_records}});
      std::move(log_samples.samples.begin(), log_samples.samples.end(), std::back_inserter(samples));
      ++result.logs_ok;
    } catch (const Error& e) {
      ++result.logs_failed;
      failed.push_back({{"log_id", log.log_id}, {"error", e.what()}});
      log_entries.push_back(
          {{"log_id", log.log_id}, {"status", "failed"}, {"split", log.split}, {"error", e.what()}});
    }
  }

  const fs::path shard_dir = out_root / "shards";
  const fs::path manifest_path = out_root / "manifest.json";
  std::error_code ec;
  fs::remove(manifest_path, ec);  // from here on there is no committed corpus until the new manifest
  fsync_directory(out_root);
  fs::create_directories(shard_dir);

  json shards = json::array();
  const auto plan = plan_shards(samples, options);
  for (std::size_t i = 0; i < plan.size(); ++i) {
    const fs::path path = shard_dir / fmt::format("{}-{:06d}.tar", options.prefix, i);
    shards.push_back(write_one_shard(path, plan[i]));
    spdlog::info("shard {} ({} samples)", path.filename().string(), plan[i].size());
  }
  remove_stale_shards(shard_dir, shards);

  json samples_per_view = json::object(), yields = json::object();
  for (const auto& [view, totals] : views) {
    samples_per_view[view] = totals.counts_json();
    yields[view] = totals.yields_json();
  }
  result.manifest = {
      {"format", "tbvgen.corpus_manifest/2"},
      {"tool_version", kToolVersion},
      {"config_hash", config_hash},
      {"viewpoint", to_string(options.viewpoint)},
      {"shard_dir", "shards"},
      {"shards", shards},
      {"logs", log_entries},
      {"failed_logs", failed},
      {"counts",
       {{"logs_ok", result.logs_ok},
        {"logs_failed", result.logs_failed},
        {"frames", result.frames},
        {"samples", samples.size()},
        {"frames_per_split", frames_per_split},
        {"samples_per_split", samples_per_split},
        {"views", samples_per_view}}},
      {"yields", yields},
  };
  result.samples = samples.size();
  result.shards = shards.size();
  write_file_atomic(manifest_path, result.manifest.dump(2) + "\n");
  return result;
}

std::string corpus_summary(const CorpusResult& result) {
  std::string text =
      fmt::format("logs: {} ok, {} failed; frames: {}; samples: {}; shards: {}\n", result.logs_ok,
                  result.logs_failed, result.frames, result.samples, result.shards);
  const json& counts = result.manifest["counts"];
  for (const auto& [split, n] : counts["samples_per_split"].items())
    text += fmt::format("  split {:<6} {:>8} samples\n", split, n.get<std::size_t>());
  for (const auto& [view, yields] : result.manifest["yields"].items()) {
    const std::size_t frames = yields["frames"].get<std::size_t>();
    text += fmt::format("  {} yields over {} frames (frames where the variant exists / share of frames):\n",
                        view, frames);
    for (ChangeType type : kAllVariants) {
      const std::string name(to_string(type));
      const json& table = yields["corpus"];
      const std::size_t n = table.contains(name) ? table[name]["examples"].get<std::size_t>() : 0;
      text += fmt::format("    {:<32} {:>8} {:>6.1f}%\n", name, n,
                          frames ? 100.0 * static_cast<double>(n) / static_cast<double>(frames) : 0.0);
    }
  }
  for (const auto& f : result.manifest["failed_logs"])
    text += fmt::format("  FAILED {}: {}\n", f["log_id"].get<std::string>(), f["error"].get<std::string>());
  return text;
}

int run_shard_main(int argc, char** argv) {
  CLI::App app(
      "Packs the per-frame outputs of every log into WebDataset tar shards OUT/shards/<prefix>-%06d.tar and "
      "writes the corpus manifest OUT/manifest.json: BEV samples (ortho, rasterize, perturb) and ego-view "
      "samples "
      "(egoview), as the config's viewpoint (bev, egoview, both) says. Logs whose stages did not all succeed "
      "are "
      "listed in the manifest as failed, with their error.",
      "tbv-shard");
  std::string config_path, out_root;
  std::vector<std::string> log_dirs;
  bool quiet = false, print_config_hash = false;
  app.add_option("--config", config_path, "YAML configuration (default: configs/default.yaml)");
  app.add_option("--out", out_root, "Output root holding OUT/<log_id>/<stage>/ of every log");
  app.add_flag("-q,--quiet", quiet, "Only warnings and errors");
  app.add_flag("--print-config-hash", print_config_hash,
               "Print the hash of the config sections read, and exit");
  app.set_version_flag("--version", std::string(kToolVersion));
  app.add_option("logs", log_dirs, "Raw log folders (their parent folder train/val/test gives the split)");
  app.footer(
      "Exit status: 0 when the corpus was written and every log is in it, 1 when some logs failed, "
      "2 on usage errors or when the corpus cannot be written.");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  init_logging("tbv-shard", quiet ? Verbosity::Quiet : Verbosity::Normal);
  try {
    const Config config =
        Config::load_file(config_path.empty() ? default_config_path() : fs::path(config_path));
    const std::vector<std::string> sections = {"viewpoint", "ingest",  "bev",     "groundmesh", "ortho",
                                               "rasterize", "perturb", "egoview", "labels",     "shard"};
    if (print_config_hash) {
      std::printf("%s\n", config.hash_of(sections).c_str());
      return 0;
    }
    TBV_CHECK(!out_root.empty() && !log_dirs.empty(), "tbv-shard",
              "--out and at least one LOG_DIR are required");
    const ShardOptions options = ShardOptions::from_config(config);
    std::vector<CorpusLog> logs;
    for (const auto& dir : log_dirs) {
      fs::path path = dir;
      if (path.filename().empty()) path = path.parent_path();
      const std::string id = path.filename().string();
      require_valid_log_id(id);
      logs.push_back({id, split_of_log_dir(path, options.default_split), fs::path(out_root) / id});
    }
    const auto start = std::chrono::steady_clock::now();
    const CorpusResult result = write_corpus(logs, out_root, options, config.hash_of(sections));
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s", corpus_summary(result).c_str());
    spdlog::info("corpus written to {} in {:.1f} s", (fs::path(out_root) / "manifest.json").string(),
                 seconds);
    return result.logs_failed == 0 ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tbv-shard: error: %s\n", e.what());
    return 2;
  }
}

}  // namespace tbv
