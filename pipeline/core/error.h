#pragma once
// Errors with context. Every failure that reaches a user names *where* it happened (a file,
// a log, a config key) and *what* is wrong, so a stage can print one honest line:
//   tbv-ingest: 7fab2350-...: calibration/intrinsics.feather: column 'fx_px' is missing
#include <fmt/format.h>

#include <stdexcept>
#include <string>

namespace tbv {

class Error : public std::runtime_error {
 public:
  Error(std::string where, std::string problem)
      : std::runtime_error(where.empty() ? problem : where + ": " + problem),
        where_(std::move(where)),
        problem_(std::move(problem)) {}

  const std::string& where() const noexcept { return where_; }
  const std::string& problem() const noexcept { return problem_; }

 private:
  std::string where_;
  std::string problem_;
};

/// A mistake in how a program was called (a wrong folder, a bad option value) rather than in its
/// input data: exit status 2 (core/tool_cli.h).
class UsageError : public Error {
 public:
  using Error::Error;
};

/// Throws tbv::Error(where, formatted problem).
template <typename... Args>
[[noreturn]] void fail(const std::string& where, fmt::format_string<Args...> format, Args&&... args) {
  throw Error(where, fmt::format(format, std::forward<Args>(args)...));
}

/// Prefixes an error's location with an outer context ("log id", "frame ts") and rethrows.
/// Use as: try { ... } catch (const Error& e) { rethrow_with_context(e, "frame 3159..."); }
[[noreturn]] inline void rethrow_with_context(const Error& e, const std::string& outer) {
  throw Error(e.where().empty() ? outer : outer + ": " + e.where(), e.problem());
}

}  // namespace tbv

/// Checks an invariant on untrusted input; on failure throws tbv::Error naming `where`.
#define TBV_CHECK(cond, where, ...)                 \
  do {                                              \
    if (!(cond)) ::tbv::fail((where), __VA_ARGS__); \
  } while (0)
