// Fuzzes the npy reader: any input must either decode or throw tbv::Error, never crash or
// over-read. A decoded array must be consistent with its shape and survive a rewrite.
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "core/error.h"
#include "formats/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  try {
    const tbv::npy::Array array = tbv::npy::read_bytes(bytes, "fuzz.npy");
    std::size_t count = 1;
    for (std::size_t dim : array.shape) count *= dim;
    if (count != array.values.size()) std::abort();
    const tbv::npy::Array back =
        tbv::npy::read_bytes(tbv::npy::write_bytes(array, tbv::npy::DType::Float32), "rewrite.npy");
    if (back.shape != array.shape || back.values.size() != array.values.size()) std::abort();
  } catch (const tbv::Error&) {
    // Rejected input: the expected outcome for most fuzz inputs.
  }
  return 0;
}
