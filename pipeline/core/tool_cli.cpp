#include "core/tool_cli.h"

#include <malloc.h>
#include <oneapi/tbb/global_control.h>

#include <algorithm>
#include <cstdio>

#include "core/error.h"
#include "core/logging.h"
#include "core/options.h"
#include "core/output_error.h"
#include "core/stage_runner.h"
#include "core/version.h"

namespace tbv {

struct ThreadLimit {
  explicit ThreadLimit(int threads)
      : control(oneapi::tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads)) {}
  oneapi::tbb::global_control control;
};

namespace {

/// The stages allocate and free canvas-sized buffers (a 2001 x 2001 RGB image is 12 MB) for every
/// frame. glibc's defaults hand such blocks back to the kernel on free (munmap, or trimming the
/// heap top), so every frame page-faults them in again: perturb spent a third of its CPU time in
/// the kernel doing so. Serving blocks up to 32 MB (glibc's maximum) from the heap and trimming it
/// only beyond 256 MB free keeps them for reuse; peak RSS does not change (docs/performance.md,
/// "Allocator").
void keep_freed_buffers_for_reuse() {
  constexpr int kHeapBlockMaxBytes = 32 << 20;
  constexpr int kTrimAboveBytes = 256 << 20;
  mallopt(M_MMAP_THRESHOLD, kHeapBlockMaxBytes);
  mallopt(M_TRIM_THRESHOLD, kTrimAboveBytes);
}

}  // namespace

std::string one_line(std::string text) {
  std::replace(text.begin(), text.end(), '\n', ' ');
  return text;
}

ToolCli::ToolCli(ToolSpec spec) : spec_(std::move(spec)), app_(spec_.description, spec_.program) {
  keep_freed_buffers_for_reuse();
  if (!spec_.config_sections.empty()) {
    app_.add_option("--config", config_path_,
                    "YAML configuration (default: configs/default.yaml; every key is documented there)");
    app_.add_option("--set", overrides_,
                    "Override a config value, e.g. --set ingest.frame_spacing_m=4 (value parsed as JSON, "
                    "else taken as a string); may be repeated")
        ->allow_extra_args(false);  // one value per --set, so positional arguments after it stay so
    // Answered as soon as it is seen, so it works without the program's required arguments.
    app_.add_flag_callback(
            "--print-options",
            [this] {
              std::printf("%s", describe_options(spec_.config_sections).c_str());
              throw CLI::Success();
            },
            "Print the config keys this program reads (type, check, default), and exit")
        ->trigger_on_parse();
  }
  if (spec_.threads)
    app_.add_option("--threads", threads_, "Worker threads (0 = all cores); outputs do not depend on it")
        ->check(CLI::NonNegativeNumber);
  app_.add_flag("-q,--quiet", quiet_, "Only warnings and errors");
  app_.add_flag("-v,--verbose", verbose_, "Debug output");
  app_.set_version_flag("--version", std::string(kToolVersion));
}

ToolCli::~ToolCli() = default;

void ToolCli::error(const std::string& message) const {
  std::fprintf(stderr, "%s: error: %s\n", spec_.program.c_str(), one_line(message).c_str());
}

std::optional<int> ToolCli::parse(int argc, char** argv) {
  try {
    app_.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app_.exit(e) == 0 ? kExitOk : kExitUsage;  // prints --help, or the usage error
  }
  init_logging(spec_.program, quiet_ ? Verbosity::Quiet : verbose_ ? Verbosity::Debug : Verbosity::Normal);
  if (!spec_.config_sections.empty()) {
    try {
      config_ = Config::load_file(config_path_.empty() ? default_config_path() : fs::path(config_path_));
      validate_config(config_);
      for (const auto& assignment : overrides_) {
        const auto eq = assignment.find('=');
        if (eq == std::string::npos) fail("--set", "expected key=value, got '{}'", assignment);
        const std::string key = assignment.substr(0, eq), text = assignment.substr(eq + 1);
        nlohmann::json value = nlohmann::json::parse(text, nullptr, false);
        if (value.is_discarded()) value = text;
        validate_assignment(key, value);
        config_.set(key, value);
      }
    } catch (const std::exception& e) {
      error(e.what());
      return kExitUsage;
    }
  }
  if (threads_ > 0) thread_limit_ = std::make_unique<ThreadLimit>(threads_);
  return std::nullopt;
}

int ToolCli::run(const std::function<int()>& body) const {
  try {
    return body();
  } catch (const OutputError& e) {
    error(fmt::format("cannot write the output: {}", e.what()));
    return kExitOutputFailed;
  } catch (const UsageError& e) {
    error(e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    error(e.what());
    return kExitInputFailed;
  }
}

}  // namespace tbv
