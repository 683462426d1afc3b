#pragma once
// NumPy .npy arrays (format versions 1, 2 and 3; C order; little-endian float16/32/64).
// Untrusted input: header, shape and sizes are checked; errors are tbv::Error(path, ...).
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace tbv::npy {

enum class DType : std::uint8_t { Float16, Float32, Float64 };

/// An array decoded to float (float16 and float64 converted), row-major.
struct Array {
  std::vector<std::size_t> shape;
  DType stored_dtype = DType::Float32;  // what the file held
  std::vector<float> values;
  std::size_t rows() const { return shape.empty() ? 0 : shape[0]; }
  std::size_t cols() const { return shape.size() < 2 ? 1 : shape[1]; }
};

Array read_file(const std::filesystem::path& path);
Array read_bytes(std::string_view bytes, const std::string& where);

/// Serialises as a version-1.0 file with the given dtype (values rounded for float16).
std::string write_bytes(const Array& array, DType dtype);
void write_file(const Array& array, DType dtype, const std::filesystem::path& path);  // atomic

}  // namespace tbv::npy
