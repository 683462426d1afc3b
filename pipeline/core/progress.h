#pragma once
// Progress lines for long work ("ortho 7fab2350: frame 3/12 (1.2 s)"), throttled to about one
// line per second so logs stay readable; always prints the last item.
#include <chrono>
#include <cstddef>
#include <string>

namespace tbv {

class Progress {
 public:
  Progress(std::string label, std::size_t total, std::string unit = "frame");
  /// Marks one more item done and maybe prints a line.
  void step(const std::string& detail = {});
  std::size_t done() const { return done_; }
  double elapsed_seconds() const;

 private:
  std::string label_, unit_;
  std::size_t total_, done_ = 0;
  std::chrono::steady_clock::time_point start_, last_print_;
};

}  // namespace tbv
