#pragma once
// One zlib stream (RFC 1950) assembled from pieces deflated separately (RFC 1951).
//
// libdeflate deflates a whole buffer into one stream whose last block is marked final. A piece
// deflated on its own becomes a *segment* once that mark is cleared and an empty stored block
// follows it (3 header bits, zero padding to a byte boundary, LEN 0x0000, NLEN 0xFFFF): the
// segment then ends on a byte boundary, and since no match of a piece reaches outside it, the
// segments of consecutive pieces, concatenated and closed by an empty final block, decode to the
// concatenation of the pieces. The zlib trailer is the Adler-32 of all of it, which
// adler32_combine() builds from the pieces' own checksums.
//
// This is what lets a PNG whose rows are deflated in bands (png_writer.h, BandedEncoder) reuse
// an unchanged band's compressed bytes in another image.
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

struct libdeflate_compressor;

namespace tbv::deflate {

/// The calling thread's libdeflate compressor for `level` (0..12), allocated on first use:
/// allocating one costs more than deflating a small image.
libdeflate_compressor* compressor(int level);

/// `size` bytes at `data`, deflated at libdeflate `level` into a segment: no final block, ends
/// on a byte boundary. Deterministic: the same bytes and level give the same segment.
std::string compress_segment(const std::uint8_t* data, std::size_t size, int level);

/// The zlib stream of the concatenated data of `segments` (each from compress_segment), whose
/// Adler-32 is `adler`.
std::string zlib_stream(const std::vector<std::string_view>& segments, std::uint32_t adler);

/// Adler-32 (RFC 1950) of `size` bytes.
std::uint32_t adler32(const std::uint8_t* data, std::size_t size);

/// The Adler-32 of A followed by B, from the Adler-32 of each and B's length.
std::uint32_t adler32_combine(std::uint32_t adler_a, std::uint32_t adler_b, std::size_t size_b);

/// Where a raw deflate stream's last block starts and where the stream ends, in bits from the
/// start of `data` (bit i is bit i % 8 of byte i / 8, as deflate packs them). Walks every block,
/// decoding the Huffman codes without producing output; throws tbv::Error on a malformed stream.
struct StreamEnd {
  std::size_t final_block_bit = 0;  // the final block's BFINAL bit
  std::size_t end_bit = 0;          // one past the final block's end-of-block code
};
StreamEnd find_stream_end(const std::uint8_t* data, std::size_t size);

}  // namespace tbv::deflate
