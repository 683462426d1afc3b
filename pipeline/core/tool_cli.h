#pragma once
// The command line every tbvgen executable shares (the per-log stages through run_stage_main,
// and tbv-manifest, tbv-report, tbv-export, tbv-accuracy, tbv-changefreq, tbv-score,
// tbv-simulate directly): one spelling of the common options, one logger, one config loader
// with validation against the declared options, and one set of exit statuses:
//
//   --config FILE   YAML configuration (default configs/default.yaml)      [tools that read one]
//   --set KEY=VALUE override a declared key (repeatable)                     [tools that read one]
//   --print-options the declared keys the tool reads, with type, default and check, and exit
//   --threads N     worker threads, 0 = all cores; outputs do not depend on it [parallel tools]
//   -q, --quiet     only warnings and errors;  -v, --verbose  debug output;  --version
//
//   exit 0  success
//   exit 1  some input failed (a log, a file), reported one line each; the rest was done
//   exit 2  usage error: bad option, unknown config key, invalid value
//   exit 3  the output cannot be written (full disk, read-only OUT); nothing half-written
#include <CLI/CLI.hpp>

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"

namespace tbv {

inline constexpr int kExitOk = 0;
inline constexpr int kExitInputFailed = 1;
inline constexpr int kExitUsage = 2;
inline constexpr int kExitOutputFailed = 3;

struct ThreadLimit;  // holds the TBB limit of --threads

struct ToolSpec {
  std::string program;      // "tbv-manifest"
  std::string description;  // first paragraph of --help
  /// Top-level config sections the tool reads; empty = the tool takes no --config/--set.
  std::vector<std::string> config_sections;
  bool threads = false;  // offers --threads
};

class ToolCli {
 public:
  explicit ToolCli(ToolSpec spec);
  ~ToolCli();

  CLI::App& app() { return app_; }
  const std::string& program() const { return spec_.program; }

  /// Parses the command line. Returns the exit status main should return when it is done
  /// (--help, --version, --print-options: 0; a usage or config error: 2, one line on stderr);
  /// otherwise logging is set up, the config loaded and validated, the thread limit applied,
  /// and std::nullopt is returned.
  std::optional<int> parse(int argc, char** argv);

  const Config& config() const { return config_; }
  int threads() const { return threads_; }

  /// Runs the tool's work: its return value is the exit status. An exception becomes one line
  /// "<program>: error: ..." and exit status 3 for a tbv::OutputError, 2 for a tbv::UsageError,
  /// 1 for any other.
  int run(const std::function<int()>& body) const;

  /// Prints "<program>: error: <message>" (one line) to stderr.
  void error(const std::string& message) const;

 private:
  ToolSpec spec_;
  CLI::App app_;
  std::string config_path_;
  std::vector<std::string> overrides_;
  int threads_ = 0;
  bool quiet_ = false, verbose_ = false;
  Config config_;
  std::unique_ptr<ThreadLimit> thread_limit_;
};

/// The text of an exception as one line (newlines become spaces).
std::string one_line(std::string text);

}  // namespace tbv
