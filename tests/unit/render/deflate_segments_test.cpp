#include "formats/deflate_segments.h"

#include <gtest/gtest.h>
#include <libdeflate.h>

#include <random>
#include <string>
#include <vector>

#include "core/error.h"

namespace tbv::deflate {
namespace {

/// Runs, repeats at many distances and noise: libdeflate emits stored, fixed and dynamic
/// blocks on it depending on the level and the part.
std::vector<std::uint8_t> mixed_bytes(std::size_t size, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<std::uint8_t> out;
  out.reserve(size);
  while (out.size() < size) {
    switch (rng() % 4) {
      case 0: out.insert(out.end(), 1 + rng() % 600, static_cast<std::uint8_t>(rng())); break;
      case 1:
        for (std::uint32_t n = 1 + rng() % 300; n > 0; --n) out.push_back(static_cast<std::uint8_t>(rng()));
        break;
      default:
        if (out.size() > 40) {  // a copy of earlier bytes
          const std::size_t from = rng() % (out.size() - 20), n = 3 + rng() % 250;
          for (std::size_t i = 0; i < n; ++i) out.push_back(out[from + i]);
        }
    }
  }
  out.resize(size);
  return out;
}

std::string raw_deflate(const std::vector<std::uint8_t>& data, int level) {
  libdeflate_compressor* c = compressor(level);
  std::string out(libdeflate_deflate_compress_bound(c, data.size()), '\0');
  out.resize(libdeflate_deflate_compress(c, data.data(), data.size(), out.data(), out.size()));
  return out;
}

std::vector<std::uint8_t> zlib_decompress(const std::string& stream, std::size_t size) {
  std::vector<std::uint8_t> out(size + 1);
  std::size_t got = 0;
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  const libdeflate_result result =
      libdeflate_zlib_decompress(d, stream.data(), stream.size(), out.data(), out.size(), &got);
  libdeflate_free_decompressor(d);
  EXPECT_EQ(result, LIBDEFLATE_SUCCESS);  // checks the Adler-32 too
  out.resize(got);
  return out;
}

TEST(DeflateSegments, FindsTheEndOfStoredFixedAndDynamicStreams) {
  // The smallest stream: an empty final block with fixed codes (1, 01, then the 7-bit EOB).
  const std::uint8_t empty[] = {0x03, 0x00};
  const StreamEnd e = find_stream_end(empty, 2);
  EXPECT_EQ(e.final_block_bit, 0u);
  EXPECT_EQ(e.end_bit, 10u);
  for (const int level : {0, 1, 6, 12}) {
    for (const std::size_t size : {std::size_t{0}, std::size_t{7}, std::size_t{5000}, std::size_t{300000}}) {
      const std::vector<std::uint8_t> data = mixed_bytes(size, static_cast<unsigned>(level * 31 + size));
      const std::string stream = raw_deflate(data, level);
      const auto* bytes = reinterpret_cast<const std::uint8_t*>(stream.data());
      const StreamEnd end = find_stream_end(bytes, stream.size());
      // libdeflate stops at the end-of-block code's byte; the final block's first bit is set.
      EXPECT_EQ((end.end_bit + 7) / 8, stream.size()) << "level " << level << ", " << size << " bytes";
      EXPECT_LT(end.final_block_bit, end.end_bit);
      EXPECT_TRUE((bytes[end.final_block_bit / 8] >> (end.final_block_bit % 8)) & 1u);
    }
  }
}

TEST(DeflateSegments, SegmentsMakeOneZlibStreamOfTheConcatenation) {
  const std::vector<std::uint8_t> data = mixed_bytes(400000, 7);
  // Uneven pieces, one of them empty; matches in the data cross every cut.
  const std::vector<std::size_t> cuts = {0, 1, 90000, 90000, 250001, 399999, 400000};
  for (const int level : {0, 1, 6}) {
    std::vector<std::string> pieces;
    std::uint32_t adler = 1;
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
      const std::uint8_t* p = data.data() + cuts[i];
      const std::size_t n = cuts[i + 1] - cuts[i];
      pieces.push_back(compress_segment(p, n, level));
      EXPECT_EQ(pieces.back().substr(pieces.back().size() - 4), std::string("\x00\x00\xFF\xFF", 4));
      adler = adler32_combine(adler, adler32(p, n), n);
    }
    const std::vector<std::string_view> views(pieces.begin(), pieces.end());
    const std::string stream = zlib_stream(views, adler);
    EXPECT_EQ(zlib_decompress(stream, data.size()), data) << "level " << level;
    // The same pieces give the same bytes.
    EXPECT_EQ(compress_segment(data.data() + 1, 89999, level), pieces[1]);
  }
}

TEST(DeflateSegments, AdlerCombineEqualsTheChecksumOfTheWhole) {
  const std::vector<std::uint8_t> data = mixed_bytes(200000, 3);
  const std::uint32_t whole = adler32(data.data(), data.size());
  for (const std::size_t cut : {std::size_t{0}, std::size_t{1}, std::size_t{65521}, std::size_t{65522},
                                std::size_t{131042}, std::size_t{199999}, std::size_t{200000}}) {
    const std::uint32_t a = adler32(data.data(), cut), b = adler32(data.data() + cut, data.size() - cut);
    EXPECT_EQ(adler32_combine(a, b, data.size() - cut), whole) << cut;
  }
  // RFC 1950's definition on a short string: "Wikipedia" is 0x11E60398.
  const std::string w = "Wikipedia";
  EXPECT_EQ(adler32_combine(adler32(reinterpret_cast<const std::uint8_t*>(w.data()), 4),
                            adler32(reinterpret_cast<const std::uint8_t*>(w.data()) + 4, 5), 5),
            0x11E60398u);
}

TEST(DeflateSegments, MalformedStreamsAreErrors) {
  const std::uint8_t reserved[] = {0x07};  // final, block type 3
  EXPECT_THROW(find_stream_end(reserved, 1), Error);
  const std::uint8_t bad_stored[] = {0x01, 0x05, 0x00, 0x00, 0x00};  // LEN 5, NLEN not its complement
  EXPECT_THROW(find_stream_end(bad_stored, 5), Error);
  const std::vector<std::uint8_t> data = mixed_bytes(50000, 11);
  const std::string stream = raw_deflate(data, 6);
  for (const std::size_t keep : {std::size_t{1}, std::size_t{3}, stream.size() / 2, stream.size() - 1})
    EXPECT_THROW(find_stream_end(reinterpret_cast<const std::uint8_t*>(stream.data()), keep), Error) << keep;
}

}  // namespace
}  // namespace tbv::deflate
