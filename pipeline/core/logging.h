#pragma once
// The one logger: spdlog's default logger, to stderr, "[tbv-ingest] message" lines.
#include <string>

namespace tbv {

enum class Verbosity { Quiet, Normal, Debug };
void init_logging(const std::string& program, Verbosity verbosity);

}  // namespace tbv
