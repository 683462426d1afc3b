#include "core/stage_runner.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>

#include "core/error.h"
#include "core/files.h"
#include "core/log_id.h"
#include "core/logging.h"
#include "core/output_error.h"
#include "core/run_instance.h"
#include "core/tool_cli.h"
#include "core/version.h"

#ifndef TBV_SOURCE_CONFIG_DIR
#define TBV_SOURCE_CONFIG_DIR ""
#endif

namespace tbv {
namespace {

fs::path executable_dir() {
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : self.parent_path();
}

/// Every regular file below `dir`, hashed, sorted by relative path (the record itself excluded).
std::vector<FileDigest> digest_outputs(const fs::path& dir) {
  std::vector<fs::path> files;
  for (const auto& entry : fs::recursive_directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().filename() != "record.json") files.push_back(entry.path());
  std::sort(files.begin(), files.end());
  std::vector<FileDigest> digests;
  digests.reserve(files.size());
  for (const auto& file : files) digests.push_back(digest_file(file, dir));
  return digests;
}

/// Replaces `final_dir` by `staging_dir` (two renames). A crash in between leaves the stage
/// folder absent, which readers treat as "not run": never half-written.
void swap_into_place(const fs::path& staging_dir, const fs::path& final_dir) {
  const fs::path old_dir =
      final_dir.parent_path() / ("." + final_dir.filename().string() + ".old-" + run_instance_id());
  std::error_code ec;
  if (fs::exists(final_dir, ec)) {
    fs::rename(final_dir, old_dir, ec);
    if (ec) fail_output(final_dir.string(), "cannot move the previous output aside: {}", ec.message());
  }
  fs::rename(staging_dir, final_dir, ec);
  if (ec) fail_output(final_dir.string(), "cannot move the new output into place: {}", ec.message());
  fsync_directory(final_dir.parent_path());
  fs::remove_all(old_dir, ec);
}

/// An exception that says the output cannot be written (full disk, read-only or unwritable
/// OUT), as opposed to a problem of the log: tbv::OutputError, or a filesystem error on a path
/// under OUT_ROOT (the stage's own fs::create_directories and the like).
std::optional<std::string> output_failure(const std::exception& e, const fs::path& out_root) {
  if (dynamic_cast<const OutputError*>(&e) != nullptr) return one_line(e.what());
  const auto* fs_error = dynamic_cast<const fs::filesystem_error*>(&e);
  if (fs_error == nullptr) return std::nullopt;
  const std::string path = fs_error->path1().lexically_normal().string();
  const std::string root = out_root.lexically_normal().string();
  if (path.rfind(root, 0) != 0) return std::nullopt;
  return fmt::format("{}: {}", path, fs_error->code().message());
}

/// Leftovers older than this from another host are removed (their run is over: make and Slurm
/// serialize a (log, stage) with scripts/stage-lock.sh); newer ones may be a live direct run.
constexpr auto kForeignLeftoverAge = std::chrono::hours(1);

struct LogResult {
  std::string log_id;
  bool ok = false;
  bool output_failed = false;  // the output could not be written: stop, exit status 3
  std::string message;
  double seconds = 0;
};

class StageRun {
 public:
  StageRun(Stage& stage, const Config& config, fs::path out_root, int threads)
      : stage_(stage), config_(config), out_root_(std::move(out_root)), threads_(threads) {}

  LogResult run_log(const fs::path& log_dir_arg) {
    const auto start = std::chrono::steady_clock::now();
    LogResult result;
    fs::path log_dir = log_dir_arg;
    if (log_dir.filename().empty()) log_dir = log_dir.parent_path();  // trailing slash
    result.log_id = log_dir.filename().string();
    try {
      require_valid_log_id(result.log_id);
    } catch (const Error& e) {
      result.message = one_line(e.what());
      return result;  // no record: an invalid id must not name a folder
    }
    StageRecord record = base_record(result.log_id);
    const fs::path final_dir = out_root_ / result.log_id / stage_.name();
    const fs::path staging =
        out_root_ / result.log_id / ("." + stage_.name() + ".staging-" + run_instance_id());
    try {
      std::error_code ec;
      if (!fs::is_directory(log_dir, ec)) fail(log_dir.string(), "not a log directory");
      remove_leftovers(out_root_ / result.log_id);
      fs::create_directories(staging);
      record.inputs = upstream_inputs(result.log_id);
      const StageContext context{config_, result.log_id, log_dir, out_root_, staging, threads_};
      StageOutcome outcome = stage_.run(context);
      record.inputs.insert(record.inputs.end(), outcome.inputs.begin(), outcome.inputs.end());
      record.outputs = digest_outputs(staging);
      record.summary = std::move(outcome.summary);
      write_record(staging, record);
      swap_into_place(staging, final_dir);
      result.ok = true;
      result.message = outcome.summary_line;
    } catch (const std::exception& e) {
      if (const auto output = output_failure(e, out_root_)) {
        // Nothing is published and no log is marked failed: the previous output (if any) stays.
        result.output_failed = true;
        result.message = *output;
        std::error_code ec;
        fs::remove_all(staging, ec);
      } else {
        // "filesystem error: status: Too many levels of symbolic links [p]" reads as "p: Too many ...".
        const auto* fs_error = dynamic_cast<const fs::filesystem_error*>(&e);
        result.message = fs_error != nullptr && !fs_error->path1().empty()
                             ? fmt::format("{}: {}", fs_error->path1().string(), fs_error->code().message())
                             : one_line(e.what());
        write_failed_record(record, staging, final_dir, result.message);
      }
    }
    result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    return result;
  }

 private:
  /// Staging and set-aside folders of this stage left by killed runs: every one except those of
  /// a live process on this host and recent ones of other hosts (run_instance_may_be_running).
  void remove_leftovers(const fs::path& log_out) const {
    std::error_code ec;
    if (!fs::is_directory(log_out, ec)) return;
    const std::string prefixes[] = {"." + stage_.name() + ".staging-", "." + stage_.name() + ".old-"};
    std::vector<fs::path> leftovers;
    for (const auto& entry : fs::directory_iterator(log_out)) {
      const std::string name = entry.path().filename().string();
      for (const std::string& prefix : prefixes) {
        if (name.rfind(prefix, 0) != 0) continue;
        const std::string owner = name.substr(prefix.size());
        if (owner == run_instance_id()) continue;
        if (run_instance_may_be_running(owner)) {
          const auto age = fs::file_time_type::clock::now() - fs::last_write_time(entry.path(), ec);
          if (ec || age < kForeignLeftoverAge) continue;
        }
        leftovers.push_back(entry.path());
      }
    }
    for (const auto& path : leftovers) fs::remove_all(path, ec);
  }

  StageRecord base_record(const std::string& log_id) const {
    StageRecord record;
    record.stage = stage_.name();
    record.log_id = log_id;
    record.tool_version = kToolVersion;
    record.config_sections = stage_.config_sections();
    record.config_hash = stage_.config_hash(config_);
    return record;
  }

  std::vector<FileDigest> upstream_inputs(const std::string& log_id) const {
    std::vector<FileDigest> inputs;
    for (const auto& upstream : stage_.upstream_stages()) {
      const fs::path dir = out_root_ / log_id / upstream;
      require_ok_record(dir);
      FileDigest digest = digest_file(record_path(dir), out_root_ / log_id);
      inputs.push_back(std::move(digest));
    }
    return inputs;
  }

  void write_failed_record(StageRecord record, const fs::path& staging, const fs::path& final_dir,
                           const std::string& message) const {
    try {
      std::error_code ec;
      fs::remove_all(staging, ec);
      fs::create_directories(staging);
      record.status = "failed";
      record.error = message;
      record.outputs.clear();
      record.summary = nlohmann::json::object();
      write_record(staging, record);
      swap_into_place(staging, final_dir);
    } catch (const std::exception& e) {
      spdlog::error("cannot record the failure: {}", one_line(e.what()));
    }
  }

  Stage& stage_;
  const Config& config_;
  fs::path out_root_;
  int threads_;
};

}  // namespace

fs::path default_config_path() {
  const fs::path local = fs::path("configs") / "default.yaml";
  std::error_code ec;
  if (fs::exists(local, ec)) return local;
  const fs::path beside_build = executable_dir() / ".." / ".." / "configs" / "default.yaml";
  if (fs::exists(beside_build, ec)) return beside_build.lexically_normal();
  return fs::path(TBV_SOURCE_CONFIG_DIR) / "default.yaml";
}

fs::path resolve_config_file(const Config& config, const std::string& name) {
  if (name.empty()) return {};
  const fs::path path(name);
  if (path.is_absolute()) return path;
  std::error_code ec;
  const fs::path beside_config = fs::path(config.origin()).parent_path() / path;
  if (fs::exists(beside_config, ec)) return beside_config;
  return default_config_path().parent_path() / path;
}

int run_stage_main(Stage& stage, int argc, char** argv) {
  const std::string program = "tbv-" + stage.name();
  ToolCli cli({program, stage.description(), stage.config_sections(), /*threads=*/true});
  CLI::App& app = cli.app();
  std::string out_root;
  std::vector<std::string> log_dirs;
  bool print_config_hash = false, print_needed = false;
  app.add_option("--out", out_root, "Output root: results go to OUT/<log_id>/" + stage.name() + "/");
  app.add_flag("--print-config-hash", print_config_hash,
               "Print the hash of the config sections this stage reads, and exit (used by make to "
               "decide what is stale)");
  app.add_flag("--print-needed", print_needed,
               "Print yes or no: whether the config's viewpoint (bev, egoview or both) needs this stage, "
               "and exit (make skips the stages a viewpoint does not need)");
  stage.add_options(app);
  app.add_option("logs", log_dirs, "Raw log folders (each named by its log id)");
  app.footer(
      "Exit status: 0 when every log succeeded, 1 when any log failed, 2 on usage errors (an unknown "
      "config key among them), 3 when the output cannot be written (disk full, read-only or unwritable "
      "OUT; nothing is published, no log is marked failed, the same command completes once OUT is "
      "writable).\n"
      "Every log gets OUT/<log_id>/" +
      stage.name() + "/record.json (status ok or failed, inputs, outputs with sha256).");
  if (const auto done = cli.parse(argc, argv)) return *done;
  const Config& config = cli.config();

  if (print_config_hash) {
    std::printf("%s\n", stage.config_hash(config).c_str());
    return kExitOk;
  }
  if (print_needed) {
    std::printf("%s\n", stage.needed_for(viewpoint_of(config)) ? "yes" : "no");
    return kExitOk;
  }
  if (out_root.empty() || log_dirs.empty()) {
    cli.error("--out and at least one LOG_DIR are required (see --help)");
    return kExitUsage;
  }
  const int threads = cli.threads();

  const auto start = std::chrono::steady_clock::now();
  StageRun run(stage, config, out_root, threads);
  int failed = 0;
  for (const auto& log_dir : log_dirs) {
    const LogResult result = run.run_log(log_dir);
    if (result.output_failed) {
      cli.error("cannot write the output: " + result.message);
      return kExitOutputFailed;  // every later log would fail the same way; re-run once OUT is writable
    }
    if (result.ok) {
      spdlog::info("{}: ok{}{} ({:.2f} s)", result.log_id, result.message.empty() ? "" : ", ", result.message,
                   result.seconds);
    } else {
      ++failed;
      cli.error(result.log_id + ": " + result.message);
    }
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  spdlog::info("summary: {} log(s), {} ok, {} failed, {:.2f} s", log_dirs.size(),
               log_dirs.size() - static_cast<std::size_t>(failed), failed, seconds);
  return failed == 0 ? kExitOk : kExitInputFailed;
}

}  // namespace tbv
