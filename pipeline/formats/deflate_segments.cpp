#include "formats/deflate_segments.h"

#include <libdeflate.h>

#include <array>
#include <memory>

#include "core/error.h"

namespace tbv::deflate {
namespace {

constexpr const char* kWhere = "deflate segment";

// ---- reading a deflate stream's bits ---------------------------------------------------------

/// Deflate's bit order: the least significant bit of each byte first. Codes are read from a
/// 64-bit buffer; peeking past the end reads zeros, consuming past it throws.
class BitReader {
 public:
  BitReader(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  std::uint32_t peek(int count) {
    refill(count);
    return static_cast<std::uint32_t>(buffer_ & ((std::uint64_t{1} << count) - 1));
  }
  void consume(int count) {
    TBV_CHECK(count <= available_, kWhere, "the stream ends inside a code");
    buffer_ >>= count;
    available_ -= count;
  }
  std::uint32_t bits(int count) {
    const std::uint32_t value = peek(count);
    consume(count);
    return value;
  }
  void align_to_byte() { consume(available_ % 8); }
  std::size_t position() const { return next_ * 8 - static_cast<std::size_t>(available_); }

 private:
  void refill(int count) {
    while (available_ < count && next_ < size_) {
      buffer_ |= std::uint64_t{data_[next_++]} << available_;
      available_ += 8;
    }
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t next_ = 0;
  std::uint64_t buffer_ = 0;
  int available_ = 0;
};

// ---- canonical Huffman codes -------------------------------------------------------------------

constexpr int kMaxCodeBits = 15;

/// A canonical Huffman code (RFC 1951 §3.2.2) from its code lengths, decoded through a table of
/// the first kTableBits bits; the rare longer codes walk the canonical order one bit at a time.
class HuffmanCode {
 public:
  HuffmanCode(const std::uint8_t* lengths, int symbols) {
    std::array<int, kMaxCodeBits + 2> offset{};
    for (int s = 0; s < symbols; ++s) ++count_[lengths[s]];
    count_[0] = 0;
    int left = 1;  // codes still available at the current length: over-subscription is malformed
    for (int len = 1; len <= kMaxCodeBits; ++len) {
      left = 2 * left - count_[len];
      TBV_CHECK(left >= 0, kWhere, "an over-subscribed Huffman code");
      offset[len + 1] = offset[len] + count_[len];
    }
    sorted_.resize(static_cast<std::size_t>(offset[kMaxCodeBits + 1]));
    for (int s = 0; s < symbols; ++s) {
      if (lengths[s] != 0)
        sorted_[static_cast<std::size_t>(offset[lengths[s]]++)] = static_cast<std::uint16_t>(s);
    }
    // Table entries: symbol * 16 + length, 0 for a prefix of a longer code.
    std::uint32_t code = 0;
    std::size_t index = 0;
    for (int len = 1; len <= kTableBits; ++len) {
      for (int i = 0; i < count_[len]; ++i, ++code, ++index) {
        const std::uint32_t reversed = reverse(code, len);
        const auto entry = static_cast<std::uint16_t>(sorted_[index] * 16 + len);
        for (std::uint32_t k = reversed; k < kTableSize; k += 1u << len) table_[k] = entry;
      }
      code <<= 1;
    }
  }

  int decode(BitReader& in) const {
    if (const std::uint16_t entry = table_[in.peek(kTableBits)]; entry != 0) {
      in.consume(entry & 15);
      return entry >> 4;
    }
    // Canonical order: the codes of each length are consecutive integers after those of the
    // shorter lengths (shifted), so one comparison per length finds the symbol.
    int code = 0, first = 0, index = 0;
    for (int len = 1; len <= kMaxCodeBits; ++len) {
      code |= static_cast<int>(in.bits(1));
      if (code - first < count_[len]) return sorted_[static_cast<std::size_t>(index + code - first)];
      index += count_[len];
      first = (first + count_[len]) << 1;
      code <<= 1;
    }
    fail(kWhere, "a code that the block's Huffman table does not have");
  }

 private:
  static constexpr int kTableBits = 10;
  static constexpr std::uint32_t kTableSize = 1u << kTableBits;

  static std::uint32_t reverse(std::uint32_t code, int len) {
    std::uint32_t out = 0;
    for (int i = 0; i < len; ++i) out |= ((code >> i) & 1u) << (len - 1 - i);
    return out;
  }

  std::array<int, kMaxCodeBits + 1> count_{};
  std::vector<std::uint16_t> sorted_;  // symbols by (length, value)
  std::array<std::uint16_t, kTableSize> table_{};
};

// Extra bits of the length codes 257..285 and of the distance codes 0..29.
constexpr std::array<std::uint8_t, 29> kLengthExtra = {0, 0, 0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 2, 2, 2,
                                                       2, 3, 3, 3, 3, 4, 4, 4, 4, 5, 5, 5, 5, 0};
constexpr std::array<std::uint8_t, 30> kDistanceExtra = {0, 0, 0, 0, 1, 1, 2, 2,  3,  3,  4,  4,  5,  5,  6,
                                                         6, 7, 7, 8, 8, 9, 9, 10, 10, 11, 11, 12, 12, 13, 13};

/// Reads one compressed block's symbols up to its end-of-block code.
void skip_symbols(BitReader& in, const HuffmanCode& literals, const HuffmanCode& distances) {
  while (true) {
    const int symbol = literals.decode(in);
    if (symbol < 256) continue;
    if (symbol == 256) return;
    TBV_CHECK(symbol <= 285, kWhere, "length code {} does not exist", symbol);
    in.bits(kLengthExtra[static_cast<std::size_t>(symbol - 257)]);
    const int distance = distances.decode(in);
    TBV_CHECK(distance < 30, kWhere, "distance code {} does not exist", distance);
    in.bits(kDistanceExtra[static_cast<std::size_t>(distance)]);
  }
}

void skip_fixed_block(BitReader& in) {
  std::array<std::uint8_t, 288> lengths{};
  for (int s = 0; s < 288; ++s)
    lengths[static_cast<std::size_t>(s)] = s < 144 ? 8 : s < 256 ? 9 : s < 280 ? 7 : 8;
  std::array<std::uint8_t, 30> distance_lengths{};
  distance_lengths.fill(5);
  static const HuffmanCode literals(lengths.data(), 288), distances(distance_lengths.data(), 30);
  skip_symbols(in, literals, distances);
}

void skip_dynamic_block(BitReader& in) {
  const int literal_count = static_cast<int>(in.bits(5)) + 257;
  const int distance_count = static_cast<int>(in.bits(5)) + 1;
  const int length_code_count = static_cast<int>(in.bits(4)) + 4;
  TBV_CHECK(literal_count <= 286 && distance_count <= 30, kWhere,
            "a dynamic block with {} literal/length and {} distance codes", literal_count, distance_count);
  static constexpr std::array<std::uint8_t, 19> kOrder = {16, 17, 18, 0, 8,  7, 9,  6, 10, 5,
                                                          11, 4,  12, 3, 13, 2, 14, 1, 15};
  std::array<std::uint8_t, 19> length_code_lengths{};
  for (int i = 0; i < length_code_count; ++i)
    length_code_lengths[kOrder[static_cast<std::size_t>(i)]] = static_cast<std::uint8_t>(in.bits(3));
  const HuffmanCode length_code(length_code_lengths.data(), 19);

  std::array<std::uint8_t, 286 + 30> lengths{};
  const int total = literal_count + distance_count;
  for (int i = 0; i < total;) {
    const int symbol = length_code.decode(in);
    if (symbol < 16) {
      lengths[static_cast<std::size_t>(i++)] = static_cast<std::uint8_t>(symbol);
      continue;
    }
    std::uint8_t value = 0;
    int repeat = 0;
    if (symbol == 16) {
      TBV_CHECK(i > 0, kWhere, "a repeated code length with nothing before it");
      value = lengths[static_cast<std::size_t>(i - 1)];
      repeat = 3 + static_cast<int>(in.bits(2));
    } else {
      repeat = symbol == 17 ? 3 + static_cast<int>(in.bits(3)) : 11 + static_cast<int>(in.bits(7));
    }
    TBV_CHECK(i + repeat <= total, kWhere, "code lengths run past the block's {} codes", total);
    for (; repeat > 0; --repeat) lengths[static_cast<std::size_t>(i++)] = value;
  }
  TBV_CHECK(lengths[256] != 0, kWhere, "a dynamic block without an end-of-block code");
  const HuffmanCode literals(lengths.data(), literal_count);
  const HuffmanCode distances(lengths.data() + literal_count, distance_count);
  skip_symbols(in, literals, distances);
}

void put_u32_be(std::string& out, std::uint32_t v) {
  for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((v >> shift) & 0xFF);
}

struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

}  // namespace

libdeflate_compressor* compressor(int level) {
  TBV_CHECK(level >= 0 && level <= 12, "deflate", "level {} is not in 0..12", level);
  thread_local std::array<std::unique_ptr<libdeflate_compressor, CompressorFree>, 13> compressors;
  auto& slot = compressors[static_cast<std::size_t>(level)];
  if (!slot) slot.reset(libdeflate_alloc_compressor(level));
  if (!slot) fail("deflate", "libdeflate_alloc_compressor({}) failed", level);
  return slot.get();
}

StreamEnd find_stream_end(const std::uint8_t* data, std::size_t size) {
  BitReader in(data, size);
  while (true) {
    const std::size_t header = in.position();
    const bool final = in.bits(1) != 0;
    switch (in.bits(2)) {
      case 0: {
        in.align_to_byte();
        const std::uint32_t len = in.bits(16), nlen = in.bits(16);
        TBV_CHECK((len ^ 0xFFFFu) == nlen, kWhere, "a stored block's length check fails");
        for (std::uint32_t i = 0; i < len; ++i) in.bits(8);
        break;
      }
      case 1: skip_fixed_block(in); break;
      case 2: skip_dynamic_block(in); break;
      default: fail(kWhere, "block type 3 is reserved");
    }
    if (final) return {header, in.position()};
  }
}

std::string compress_segment(const std::uint8_t* data, std::size_t size, int level) {
  libdeflate_compressor* c = compressor(level);
  std::string out(libdeflate_deflate_compress_bound(c, size) + 5, '\0');
  auto* bytes = reinterpret_cast<std::uint8_t*>(out.data());
  const std::size_t n = libdeflate_deflate_compress(c, data, size, bytes, out.size());
  TBV_CHECK(n > 0, kWhere, "libdeflate_deflate_compress failed ({} bytes in)", size);
  const StreamEnd end = find_stream_end(bytes, n);
  bytes[end.final_block_bit / 8] &= static_cast<std::uint8_t>(~(1u << (end.final_block_bit % 8)));
  // An empty stored block after the end-of-block code: its 3 header bits (not final, type 0)
  // and the padding are zero bits, then LEN and NLEN.
  const std::size_t aligned = (end.end_bit + 3 + 7) / 8;
  for (std::size_t bit = end.end_bit; bit < aligned * 8; ++bit)
    bytes[bit / 8] &= static_cast<std::uint8_t>(~(1u << (bit % 8)));
  out.resize(aligned);
  out.append("\x00\x00\xFF\xFF", 4);
  return out;
}

std::string zlib_stream(const std::vector<std::string_view>& segments, std::uint32_t adler) {
  std::size_t size = 2 + 2 + 4;
  for (const std::string_view s : segments) size += s.size();
  std::string out;
  out.reserve(size);
  out += "\x78\x9C";  // deflate, 32 KB window; FLEVEL is informative only
  for (const std::string_view s : segments) out += s;
  out.append("\x03\x00", 2);  // an empty final block: BFINAL 1, fixed codes, end-of-block (7 zero bits)
  put_u32_be(out, adler);
  return out;
}

std::uint32_t adler32(const std::uint8_t* data, std::size_t size) {
  return libdeflate_adler32(1, data, size);
}

std::uint32_t adler32_combine(std::uint32_t adler_a, std::uint32_t adler_b, std::size_t size_b) {
  // Adler-32 is (s1, s2) mod 65521 with s1 = 1 + sum of the bytes and s2 = the sum of s1 after
  // each byte. Appending B adds B's byte sum to s1, and to s2 B's own s2 plus, for each of B's
  // bytes, A's part of s1 less the 1 that B's checksum already counted.
  constexpr std::uint64_t kMod = 65521;
  const std::uint64_t rem = size_b % kMod;
  const std::uint64_t a1 = adler_a & 0xFFFF, a2 = adler_a >> 16;
  const std::uint64_t b1 = adler_b & 0xFFFF, b2 = adler_b >> 16;
  const std::uint64_t s1 = (a1 + b1 + kMod - 1) % kMod;
  const std::uint64_t s2 = (a2 + b2 + rem * a1 % kMod + kMod - rem) % kMod;
  return static_cast<std::uint32_t>((s2 << 16) | s1);
}

}  // namespace tbv::deflate
