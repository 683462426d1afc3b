#pragma once
// Content hashes. SHA-256 identifies inputs and outputs in the manifest; stable_hash64 derives
// seeds (it is fixed forever: changing it would change every synthetic negative).
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

namespace tbv {

/// Incremental SHA-256 (FIPS 180-4).
class Sha256 {
 public:
  Sha256();
  void update(std::span<const std::uint8_t> bytes);
  void update(std::string_view bytes);
  std::array<std::uint8_t, 32> digest();  // finalises; call once
  std::string hex_digest();               // lower-case hex of digest()

 private:
  void compress(const std::uint8_t* block);
  std::array<std::uint32_t, 8> state_;
  std::array<std::uint8_t, 64> buffer_{};
  std::size_t buffered_ = 0;
  std::uint64_t total_bytes_ = 0;
};

std::string sha256_hex(std::string_view bytes);
/// Hashes a file in 1 MiB pieces; throws tbv::Error(path, ...) if it cannot be read.
std::string sha256_file(const std::filesystem::path& path);

/// A stable 64-bit hash (FNV-1a followed by a splitmix64 finaliser) for deriving seeds.
std::uint64_t stable_hash64(std::string_view bytes);
/// Combines hashes in order: stable_hash64 of their little-endian bytes.
std::uint64_t hash_combine(std::uint64_t a, std::uint64_t b);

}  // namespace tbv
