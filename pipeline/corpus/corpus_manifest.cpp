#include "corpus/corpus_manifest.h"

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <map>
#include <set>

#include "core/config.h"
#include "core/error.h"
#include "core/files.h"
#include "core/log_id.h"
#include "core/logging.h"
#include "core/manifest.h"
#include "core/stage_runner.h"
#include "core/tool_cli.h"
#include "core/version.h"
#include "corpus/corpus_shards.h"
#include "map/change_type.h"

namespace tbv {
namespace fs = std::filesystem;
using nlohmann::json;

const std::vector<std::string>& corpus_config_sections() {
  // Every per-log stage's sections (StageGraph.TheCorpusHashCoversTheConfigSectionsOfEveryStage).
  static const std::vector<std::string> sections = {"viewpoint",  "ingest", "images",    "bev",
                                                    "groundmesh", "ortho",  "rasterize", "perturb",
                                                    "egoview",    "labels", "shard",     "splits"};
  return sections;
}

namespace {

using Counts = std::map<std::string, std::size_t>;

void add_counts(Counts& into, const json& counts) {
  for (const auto& [key, n] : counts.items()) into[key] += n.get<std::size_t>();
}

/// Corpus-wide counts and yields of one view, summed over the logs' shard records.
struct ViewTotals {
  std::size_t frames = 0, samples = 0, examples = 0;
  Counts examples_per_variant, frames_per_real_change_category, yields;
  json per_log = json::object();

  void add_log(const std::string& log_id, const json& view) {
    frames += view.at("frames").get<std::size_t>();
    samples += view.at("samples").get<std::size_t>();
    examples += view.at("examples").get<std::size_t>();
    add_counts(examples_per_variant, view.at("examples_per_variant"));
    add_counts(frames_per_real_change_category, view.at("frames_per_real_change_category"));
    add_counts(yields, view.at("yields"));
    per_log[log_id] = {{"frames", view.at("frames")}, {"variants", view.at("yields")}};
  }
  json counts_json() const {
    return {{"frames", frames},
            {"samples", samples},
            {"examples", examples},
            {"examples_per_variant", examples_per_variant},
            {"frames_per_real_change_category", frames_per_real_change_category}};
  }
  json yields_json() const {
    json corpus = json::object();
    for (const auto& [variant, n] : yields)
      corpus[variant] = {
          {"examples", n},
          {"share_of_frames", frames ? static_cast<double>(n) / static_cast<double>(frames) : 0.0}};
    return {{"frames", frames}, {"corpus", corpus}, {"per_log", per_log}};
  }
};

/// The log's shard record when it is complete and current; tbv::Error naming what is wrong
/// otherwise (the log is then listed as failed).
json current_shard_record(const fs::path& out_root, const std::string& log_id,
                          const ManifestOptions& options) {
  require_valid_log_id(log_id);
  const fs::path stage_dir = out_root / log_id / "shard";
  const auto record = read_record(stage_dir);
  if (!record) fail(record_path(stage_dir).string(), "stage 'shard' has not run for this log");
  if (!record->ok()) throw Error("", record->error);  // already names the file and the problem
  TBV_CHECK(record->config_hash == options.shard_config_hash, record_path(stage_dir).string(),
            "made with another configuration (re-run make corpus)");
  const fs::path path = log_shard_record_path(out_root, log_id);
  json shards;
  try {
    shards = json::parse(read_file(path));
  } catch (const json::exception& e) {
    fail(path.string(), "malformed JSON: {}", e.what());
  }
  TBV_CHECK(shards.value("format", "") == "tbvgen.log_shards/1", path.string(), "not a log shard record");
  for (const auto& shard : shards.at("shards")) {
    const fs::path file = out_root / "shards" / shard.at("name").get<std::string>();
    std::error_code ec;
    const auto bytes = fs::file_size(file, ec);
    TBV_CHECK(!ec && bytes == shard.at("bytes").get<std::uint64_t>(), file.string(),
              "missing, or not the size {} lists (re-run make corpus)", path.string());
  }
  return shards;
}

/// Deletes what OUT/shards/ holds beyond the listed shards: shards of logs no longer in the
/// corpus or of failed logs, and temporary files of killed runs.
std::size_t remove_unlisted(const fs::path& shard_dir, const std::set<std::string>& listed) {
  std::error_code ec;
  if (!fs::is_directory(shard_dir, ec)) return 0;
  std::vector<fs::path> unlisted;
  for (const auto& entry : fs::directory_iterator(shard_dir)) {
    const std::string name = entry.path().filename().string();
    const bool temporary = name.rfind(".", 0) == 0 && name.find(".tmp-") != std::string::npos;
    if (temporary || (entry.path().extension() == ".tar" && !listed.count(name)))
      unlisted.push_back(entry.path());
  }
  for (const auto& path : unlisted) fs::remove(path, ec);
  return unlisted.size();
}

}  // namespace

ManifestResult merge_corpus_manifest(const std::vector<std::string>& input_ids, const fs::path& out_root,
                                     const ManifestOptions& options) {
  std::vector<std::string> log_ids = input_ids;
  std::sort(log_ids.begin(), log_ids.end());
  log_ids.erase(std::unique(log_ids.begin(), log_ids.end()), log_ids.end());

  ManifestResult result;
  json log_entries = json::array(), failed = json::array(), shards = json::array();
  std::set<std::string> listed;
  Counts frames_per_split, samples_per_split, examples_per_split, examples_per_variant;
  std::map<std::string, ViewTotals> views;
  std::size_t bad_images_skipped = 0, logs_with_bad_images = 0;
  Counts bad_images_per_stage;
  for (const auto& log_id : log_ids) {
    json record;
    try {
      record = current_shard_record(out_root, log_id, options);
    } catch (const Error& e) {
      ++result.logs_failed;
      failed.push_back({{"log_id", log_id}, {"error", e.what()}});
      log_entries.push_back({{"log_id", log_id}, {"status", "failed"}, {"error", e.what()}});
      continue;
    }
    ++result.logs_ok;
    const json& log = record.at("log");
    const std::string split = log.at("split");
    result.frames += log.at("frames").get<std::size_t>();
    result.samples += log.at("samples").get<std::size_t>();
    result.examples += log.at("examples").get<std::size_t>();
    frames_per_split[split] += log.at("frames").get<std::size_t>();
    samples_per_split[split] += log.at("samples").get<std::size_t>();
    examples_per_split[split] += log.at("examples").get<std::size_t>();
    if (const auto bad = log.find("bad_images"); bad != log.end() && bad->is_object()) {
      const std::size_t skipped = bad->value("skipped", std::size_t{0});
      bad_images_skipped += skipped;
      logs_with_bad_images += skipped > 0 ? 1 : 0;
      const json stages = bad->value("stages", json::object());
      for (const auto& [stage, entry] : stages.items())
        bad_images_per_stage[stage] += entry.value("images", std::size_t{0});
    }
    for (const auto& [view, counts] : record.at("views").items()) {
      views[view].add_log(log_id, counts);
      add_counts(examples_per_variant, counts.at("examples_per_variant"));
    }
    for (const auto& shard : record.at("shards")) {
      listed.insert(shard.at("name").get<std::string>());
      shards.push_back(shard);
    }
    log_entries.push_back(log);  // as the shard stage wrote it: new per-log fields pass through
  }

  json counts_per_view = json::object(), yields = json::object();
  for (const auto& [view, totals] : views) {
    counts_per_view[view] = totals.counts_json();
    yields[view] = totals.yields_json();
  }
  result.shards = shards.size();
  result.manifest = {
      {"format", "tbvgen.corpus_manifest/3"},
      {"tool_version", kToolVersion},
      {"config_hash", options.config_hash},
      {"viewpoint", to_string(options.viewpoint)},
      {"splits", options.splits},
      {"shard_dir", "shards"},
      {"shards", shards},
      {"logs", log_entries},
      {"failed_logs", failed},
      {"counts",
       {{"logs_ok", result.logs_ok},
        {"logs_failed", result.logs_failed},
        {"frames", result.frames},
        {"samples", result.samples},
        {"examples", result.examples},
        {"shards", result.shards},
        {"examples_per_variant", examples_per_variant},
        {"frames_per_split", frames_per_split},
        {"samples_per_split", samples_per_split},
        {"examples_per_split", examples_per_split},
        {"views", counts_per_view},
        {"bad_images",
         {{"skipped", bad_images_skipped},
          {"logs", logs_with_bad_images},
          {"per_stage", bad_images_per_stage}}}}},
      {"yields", yields},
  };

  const fs::path manifest_path = out_root / "manifest.json";
  const std::string text = result.manifest.dump(2) + "\n";
  std::error_code ec;
  if (!fs::exists(manifest_path, ec) || read_file(manifest_path) != text) {
    write_file_atomic(manifest_path, text);
    result.written = true;
  }
  // After the manifest: a reader of the new manifest needs none of these files.
  result.unlisted_shards_removed = remove_unlisted(out_root / "shards", listed);
  return result;
}

std::string corpus_summary(const ManifestResult& result) {
  std::string text = fmt::format(
      "logs: {} ok, {} failed; frames: {}; samples: {}; examples: {}; shards: {}\n", result.logs_ok,
      result.logs_failed, result.frames, result.samples, result.examples, result.shards);
  const json& counts = result.manifest["counts"];
  for (const auto& [split, n] : counts["samples_per_split"].items())
    text += fmt::format("  split {:<6} {:>8} samples {:>8} examples\n", split, n.get<std::size_t>(),
                        counts["examples_per_split"][split].get<std::size_t>());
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
  if (const json& bad = counts["bad_images"]; bad["skipped"].get<std::size_t>() > 0)
    text += fmt::format("  bad camera images left out (images.bad_image: skip): {} in {} log(s)\n",
                        bad["skipped"].get<std::size_t>(), bad["logs"].get<std::size_t>());
  for (const auto& f : result.manifest["failed_logs"])
    text += fmt::format("  FAILED {}: {}\n", f["log_id"].get<std::string>(), f["error"].get<std::string>());
  return text;
}

namespace {

/// Log ids from raw log folders (their names), given on the command line or in a list file.
std::vector<std::string> log_ids_of(std::vector<std::string> dirs, const std::string& list_file) {
  if (!list_file.empty()) {
    std::ifstream file_in;
    if (list_file != "-") {
      file_in.open(list_file);
      TBV_CHECK(file_in.good(), list_file, "cannot read the log list");
    }
    std::istream& in = list_file == "-" ? std::cin : file_in;
    for (std::string line; std::getline(in, line);)
      if (!line.empty() && line[0] != '#') dirs.push_back(line);
  }
  std::vector<std::string> ids;
  for (const auto& dir : dirs) {
    fs::path path = dir;
    if (path.filename().empty()) path = path.parent_path();
    ids.push_back(path.filename().string());
  }
  return ids;
}

}  // namespace

int run_manifest_main(int argc, char** argv) {
  ToolCli cli(
      {"tbv-manifest",
       "Merges the per-log shard records (OUT/<log_id>/shard/shards.json, written by tbv-shard) into "
       "the corpus manifest OUT/manifest.json, the commit record of the corpus: every shard with its "
       "sha256, bytes and samples, every log (failed ones with their error), counts and yields. Copies "
       "no sample bytes. Deletes the shards in OUT/shards/ that the manifest does not list.",
       corpus_config_sections(), false});
  std::string out_root, list_file;
  std::vector<std::string> log_dirs;
  cli.app()
      .add_option("--out", out_root, "Output root holding OUT/<log_id>/ of every log and OUT/shards/")
      ->required();
  cli.app().add_option("--log-list", list_file,
                       "A file with one raw log folder per line ('-': standard input)");
  cli.app().add_option("logs", log_dirs, "Raw log folders (each named by its log id)");
  cli.app().footer(
      "Exit status: 0 when every log is in the corpus, 1 when some logs failed (they are listed in the "
      "manifest) or a shard record cannot be read, 2 on usage errors, 3 when the manifest cannot be "
      "written.");
  if (const auto done = cli.parse(argc, argv)) return *done;
  return cli.run([&] {
    const Config& config = cli.config();
    const std::vector<std::string> ids = log_ids_of(log_dirs, list_file);
    if (ids.empty()) {
      cli.error("no logs given (LOG_DIR... or --log-list)");
      return kExitUsage;
    }
    const ManifestOptions options{config.hash_of(corpus_config_sections()), ShardStage().config_hash(config),
                                  viewpoint_of(config), SplitPolicy::from_config(config).to_json()};
    const auto start = std::chrono::steady_clock::now();
    const ManifestResult result = merge_corpus_manifest(ids, out_root, options);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::printf("%s", corpus_summary(result).c_str());
    std::fflush(stdout);  // the summary before the log line, also through a pipe
    spdlog::info("{} {} in {:.2f} s{}", (fs::path(out_root) / "manifest.json").string(),
                 result.written ? "written" : "up to date", seconds,
                 result.unlisted_shards_removed ? fmt::format(", {} unlisted file(s) removed from shards/",
                                                              result.unlisted_shards_removed)
                                                : "");
    return result.logs_failed == 0 ? kExitOk : kExitInputFailed;
  });
}

}  // namespace tbv
