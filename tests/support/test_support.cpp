#include "test_support.h"

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "core/stage_runner.h"

namespace tbv::testing {

std::optional<fs::path> sample_data() {
  return find_sample_data(TBV_DEFAULT_SAMPLE_DATA);
}

fs::path source_dir() {
  return TBV_SOURCE_DIR;
}
fs::path binary_dir() {
  return TBV_BINARY_DIR;
}

ScratchDir::ScratchDir() {
  static std::atomic<int> counter{0};
  const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info ? std::string(info->test_suite_name()) + "." + info->name() : "test";
  for (char& c : name)
    if (c == '/') c = '_';
  path_ = binary_dir() / "test-scratch" /
          (name + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  fs::remove_all(path_);
  fs::create_directories(path_);
}

ScratchDir::~ScratchDir() {
  if (std::getenv("TBV_KEEP_TEST_DIRS") == nullptr) {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
}

std::string shell_quote(const fs::path& path) {
  // Appended piece by piece: g++ 12 at -O3 warns falsely (-Wrestrict) on "'" + string + "'".
  std::string quoted = "'";
  for (char c : path.string()) {
    if (c == '\'')
      quoted += "'\\''";
    else
      quoted += c;
  }
  quoted += '\'';
  return quoted;
}

CommandResult run_command(const std::string& command) {
  CommandResult result;
  const std::string full = command + " 2>&1";
  FILE* pipe = ::popen(full.c_str(), "r");
  if (!pipe) return result;
  std::array<char, 4096> buffer{};
  std::size_t n = 0;
  while ((n = std::fread(buffer.data(), 1, buffer.size(), pipe)) > 0) result.output.append(buffer.data(), n);
  const int status = ::pclose(pipe);
  result.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return result;
}

std::string last_line(const std::string& text) {
  std::istringstream in(text);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last;
}

int run_stage(Stage& stage, std::vector<std::string> args) {
  std::vector<char*> argv;
  static std::string program = "tbv-test";
  argv.push_back(program.data());
  for (auto& a : args) argv.push_back(a.data());
  return run_stage_main(stage, static_cast<int>(argv.size()), argv.data());
}

}  // namespace tbv::testing
