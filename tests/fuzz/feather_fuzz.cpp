// libFuzzer target for the Feather V2 reader: any input must either parse into a table whose
// every value can be read, or fail with tbv::Error. Anything else (a crash, an over-read found by
// the sanitizers, another exception type) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "core/error.h"
#include "formats/feather.h"

namespace {

// Reads every value of every column through the public API.
std::size_t touch_all(const tbv::feather::Table& table) {
  std::size_t checksum = table.num_rows() + table.num_batches() + table.metadata().size();
  for (const auto& column : table.columns()) {
    checksum += column.null_count();
    for (std::size_t row = 0; row < column.size(); ++row) checksum += column.is_valid(row) ? 1 : 0;
    if (column.type() == tbv::feather::Type::Utf8) {
      for (const auto& s : column.strings()) checksum += s.size();
    } else {
      for (double v : column.to_doubles()) checksum += v == v ? 1 : 0;
    }
    (void)table.column(column.name());
  }
  return checksum;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const auto table = tbv::feather::Table::read_bytes(
        std::string_view(reinterpret_cast<const char*>(data), size), "fuzz-input");
    volatile std::size_t sink = touch_all(table);
    (void)sink;
  } catch (const tbv::Error&) {
    // Rejected cleanly: the expected outcome for corrupt input.
  }
  return 0;
}
