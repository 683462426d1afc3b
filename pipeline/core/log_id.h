#pragma once
// Log ids name folders under the output root, so they are validated before any path is built:
// a hostile or broken id ("../x", "a/b", "") must never make a stage write outside OUT_ROOT.
#include <string>
#include <string_view>

namespace tbv {

/// True for ids made of [A-Za-z0-9_.-], 1..128 characters, not starting with '.'.
bool is_valid_log_id(std::string_view id);
/// Throws tbv::Error(id, "...") unless is_valid_log_id(id).
void require_valid_log_id(std::string_view id);

}  // namespace tbv
