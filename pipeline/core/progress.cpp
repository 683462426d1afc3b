#include "core/progress.h"

#include <spdlog/spdlog.h>

namespace tbv {

Progress::Progress(std::string label, std::size_t total, std::string unit)
    : label_(std::move(label)),
      unit_(std::move(unit)),
      total_(total),
      start_(std::chrono::steady_clock::now()),
      last_print_(start_) {}

void Progress::step(const std::string& detail) {
  ++done_;
  const auto now = std::chrono::steady_clock::now();
  if (done_ < total_ && now - last_print_ < std::chrono::seconds(1)) return;
  last_print_ = now;
  spdlog::info("{}: {} {}/{} ({:.1f} s){}{}", label_, unit_, done_, total_, elapsed_seconds(),
               detail.empty() ? "" : " ", detail);
}

double Progress::elapsed_seconds() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

}  // namespace tbv
