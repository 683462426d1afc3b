#include "core/log_id.h"

#include "core/error.h"

namespace tbv {

bool is_valid_log_id(std::string_view id) {
  if (id.empty() || id.size() > 128 || id.front() == '.') return false;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                    c == '-' || c == '.';
    if (!ok) return false;
  }
  return true;
}

void require_valid_log_id(std::string_view id) {
  if (!is_valid_log_id(id))
    fail(std::string(id),
         "not a valid log id (allowed: letters, digits, '_', '-', '.'; no path separators, "
         "not starting with '.')");
}

}  // namespace tbv
