#include "formats/png_writer.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>

#include "core/error.h"

namespace tbv::png {
namespace {

constexpr std::uint8_t kColourGray = 0, kColourRgb = 2, kColourPalette = 3, kColourRgba = 6;

// ---- colour counting / palette ------------------------------------------------------------

// A small open-addressing set of 24-bit colours -> index (at most 256 entries, 1024 slots).
class ColourTable {
 public:
  static constexpr std::uint32_t kEmpty = 0xFFFFFFFFu;

  /// The index of `key`, adding it if new; -1 once a 257th colour appears.
  int index_of(std::uint32_t key) {
    std::uint32_t slot = (key * 2654435761u) >> 22;  // 10 bits
    while (true) {
      if (keys_[slot] == key) return values_[slot];
      if (keys_[slot] == kEmpty) break;
      slot = (slot + 1) & 1023u;
    }
    if (colours_.size() == 256) return -1;
    keys_[slot] = key;
    values_[slot] = static_cast<std::uint8_t>(colours_.size());
    colours_.push_back(key);
    return values_[slot];
  }
  const std::vector<std::uint32_t>& colours() const { return colours_; }

 private:
  std::array<std::uint32_t, 1024> keys_ = make_empty();
  std::array<std::uint8_t, 1024> values_{};
  std::vector<std::uint32_t> colours_;

  static std::array<std::uint32_t, 1024> make_empty() {
    std::array<std::uint32_t, 1024> keys;
    keys.fill(kEmpty);
    return keys;
  }
};

std::uint32_t key_at(const std::uint8_t* px, int channels) {
  return channels == 1 ? px[0] : (std::uint32_t{px[0]} << 16) | (std::uint32_t{px[1]} << 8) | px[2];
}

// Writes every pixel's palette index into `indices` (CV_8UC1, the image's size), stopping
// (false) at the 257th colour. Flat runs hit the last-colour cache, so a map raster costs about
// one compare and one store per pixel; the channel count is a template argument so the inner
// loop has no branch on it.
template <int Channels>
bool index_pixels(const cv::Mat& image, ColourTable& table, cv::Mat& indices) {
  std::uint32_t last_key = ColourTable::kEmpty;
  int last_index = -1;
  for (int row = 0; row < image.rows; ++row) {
    const std::uint8_t* px = image.ptr<std::uint8_t>(row);
    std::uint8_t* out = indices.ptr<std::uint8_t>(row);
    for (int col = 0; col < image.cols; ++col, px += Channels) {
      const std::uint32_t key = key_at(px, Channels);
      if (key != last_key) {
        last_index = table.index_of(key);
        if (last_index < 0) return false;
        last_key = key;
      }
      out[col] = static_cast<std::uint8_t>(last_index);
    }
  }
  return true;
}

bool palette_candidate(const cv::Mat& image) {
  return !image.empty() && image.depth() == CV_8U && (image.channels() == 1 || image.channels() == 3);
}

// ---- scanlines ------------------------------------------------------------------------------

std::uint8_t paeth(int a, int b, int c) {
  const int p = a + b - c;
  const int pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return static_cast<std::uint8_t>(a);
  if (pb <= pc) return static_cast<std::uint8_t>(b);
  return static_cast<std::uint8_t>(c);
}

// Filters one row of `n` bytes (`bpp` bytes per pixel, at least 1) with `filter` into `out`.
void filter_row(Filter filter, const std::uint8_t* row, const std::uint8_t* prev, std::size_t n,
                std::size_t bpp, std::uint8_t* out) {
  switch (filter) {
    case Filter::None: std::memcpy(out, row, n); return;
    case Filter::Sub:
      for (std::size_t i = 0; i < n; ++i)
        out[i] = static_cast<std::uint8_t>(row[i] - (i >= bpp ? row[i - bpp] : 0));
      return;
    case Filter::Up:
      for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(row[i] - prev[i]);
      return;
    case Filter::Average:
      for (std::size_t i = 0; i < n; ++i) {
        const int left = i >= bpp ? row[i - bpp] : 0;
        out[i] = static_cast<std::uint8_t>(row[i] - ((left + prev[i]) >> 1));
      }
      return;
    case Filter::Paeth:
      for (std::size_t i = 0; i < n; ++i) {
        const int left = i >= bpp ? row[i - bpp] : 0;
        const int up_left = i >= bpp ? prev[i - bpp] : 0;
        out[i] = static_cast<std::uint8_t>(row[i] - paeth(left, prev[i], up_left));
      }
      return;
    case Filter::Adaptive: break;
  }
  fail("png encode", "filter_row: no single filter for Adaptive");
}

std::size_t signed_magnitude(const std::uint8_t* bytes, std::size_t n) {
  std::size_t sum = 0;
  for (std::size_t i = 0; i < n; ++i)
    sum += static_cast<std::size_t>(std::abs(static_cast<std::int8_t>(bytes[i])));
  return sum;
}

// The filtered image data (filter byte + row bytes per row) of `rows` rows of `n` bytes each,
// read through `row_bytes(r)`.
template <typename RowBytes>
std::vector<std::uint8_t> filtered_scanlines(int rows, std::size_t n, std::size_t bpp, Filter filter,
                                             RowBytes row_bytes) {
  std::vector<std::uint8_t> out(static_cast<std::size_t>(rows) * (n + 1));
  const std::vector<std::uint8_t> zero_row(n, 0);
  std::vector<std::uint8_t> trial(filter == Filter::Adaptive ? n : 0);
  const std::uint8_t* prev = zero_row.data();
  for (int r = 0; r < rows; ++r) {
    const std::uint8_t* row = row_bytes(r);
    std::uint8_t* dst = &out[static_cast<std::size_t>(r) * (n + 1)];
    if (filter != Filter::Adaptive) {
      dst[0] = static_cast<std::uint8_t>(filter);
      filter_row(filter, row, prev, n, bpp, dst + 1);
    } else {
      std::size_t best = SIZE_MAX;
      for (const Filter f : {Filter::None, Filter::Sub, Filter::Up, Filter::Average, Filter::Paeth}) {
        filter_row(f, row, prev, n, bpp, trial.data());
        const std::size_t cost = signed_magnitude(trial.data(), n);
        if (cost < best) {
          best = cost;
          dst[0] = static_cast<std::uint8_t>(f);
          std::memcpy(dst + 1, trial.data(), n);
        }
      }
    }
    prev = row;
  }
  return out;
}

// ---- chunks ---------------------------------------------------------------------------------

void put_u32(std::string& out, std::uint32_t v) {
  const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                         static_cast<char>(v)};
  out.append(bytes, 4);
}

void put_chunk(std::string& out, const char type[5], const void* data, std::size_t size) {
  TBV_CHECK(size <= 0x7FFFFFFFu, "png encode", "chunk {} too large ({} bytes)", type, size);
  put_u32(out, static_cast<std::uint32_t>(size));
  const std::size_t start = out.size();
  out.append(type, 4);
  if (size > 0) out.append(static_cast<const char*>(data), size);
  put_u32(out, libdeflate_crc32(0, out.data() + start, out.size() - start));
}

struct CompressorFree {
  void operator()(libdeflate_compressor* c) const { libdeflate_free_compressor(c); }
};

// One compressor per thread and level: allocating one costs more than a small image.
libdeflate_compressor* compressor(int level) {
  thread_local std::array<std::unique_ptr<libdeflate_compressor, CompressorFree>, 13> compressors;
  auto& slot = compressors[static_cast<std::size_t>(level)];
  if (!slot) slot.reset(libdeflate_alloc_compressor(level));
  if (!slot) fail("png encode", "libdeflate_alloc_compressor({}) failed", level);
  return slot.get();
}

struct Header {
  int width = 0;
  int height = 0;
  int bit_depth = 8;
  std::uint8_t colour_type = kColourGray;
};

std::string assemble(const Header& header, const std::vector<std::uint8_t>& scanlines, int level,
                     const std::vector<std::uint32_t>* palette) {
  libdeflate_compressor* c = compressor(level);
  std::string zdata(libdeflate_zlib_compress_bound(c, scanlines.size()), '\0');
  const std::size_t zsize =
      libdeflate_zlib_compress(c, scanlines.data(), scanlines.size(), zdata.data(), zdata.size());
  TBV_CHECK(zsize > 0, "png encode", "libdeflate_zlib_compress failed ({} bytes in)", scanlines.size());

  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<std::uint32_t>(header.width));
  put_u32(ihdr, static_cast<std::uint32_t>(header.height));
  ihdr += static_cast<char>(header.bit_depth);
  ihdr += static_cast<char>(header.colour_type);
  ihdr.append(3, '\0');  // deflate, adaptive filtering (per-row filter byte), no interlace
  put_chunk(out, "IHDR", ihdr.data(), ihdr.size());
  if (palette != nullptr) {
    std::string plte;
    for (const std::uint32_t key : *palette) {
      plte += static_cast<char>(key >> 16);
      plte += static_cast<char>(key >> 8);
      plte += static_cast<char>(key);
    }
    put_chunk(out, "PLTE", plte.data(), plte.size());
  }
  put_chunk(out, "IDAT", zdata.data(), zsize);
  put_chunk(out, "IEND", nullptr, 0);
  return out;
}

int index_bit_depth(std::size_t colours) {
  if (colours <= 2) return 1;
  if (colours <= 4) return 2;
  if (colours <= 16) return 4;
  return 8;
}

std::string encode_palette(const Indexed& indexed, const EncodeOptions& options) {
  const cv::Mat& indices = indexed.indices;
  Header header{indices.cols, indices.rows, index_bit_depth(indexed.palette.size()), kColourPalette};
  const int per_byte = 8 / header.bit_depth;
  const std::size_t n = (static_cast<std::size_t>(indices.cols) + per_byte - 1) / per_byte;
  std::vector<std::uint8_t> packed(header.bit_depth == 8 ? 0 : n);
  const auto row_bytes = [&](int r) -> const std::uint8_t* {
    const std::uint8_t* src = indices.ptr<std::uint8_t>(r);
    if (header.bit_depth == 8) return src;
    // Sub-byte indices are packed leftmost pixel in the high bits (PNG byte order).
    std::fill(packed.begin(), packed.end(), 0);
    for (int col = 0; col < indices.cols; ++col) {
      const int shift = 8 - header.bit_depth * (col % per_byte + 1);
      packed[static_cast<std::size_t>(col / per_byte)] |= static_cast<std::uint8_t>(src[col] << shift);
    }
    return packed.data();
  };
  // Sub-byte rows are packed into one reused buffer, so the previous row must be copied.
  std::vector<std::uint8_t> scanlines;
  if (header.bit_depth == 8) {
    scanlines = filtered_scanlines(indices.rows, n, 1, options.palette_filter, row_bytes);
  } else {
    std::vector<std::uint8_t> all(static_cast<std::size_t>(indices.rows) * n);
    for (int r = 0; r < indices.rows; ++r)
      std::memcpy(&all[static_cast<std::size_t>(r) * n], row_bytes(r), n);
    scanlines = filtered_scanlines(indices.rows, n, 1, options.palette_filter,
                                   [&](int r) { return &all[static_cast<std::size_t>(r) * n]; });
  }
  std::vector<std::uint32_t> palette;
  palette.reserve(indexed.palette.size());
  for (const auto& rgb : indexed.palette)
    palette.push_back((std::uint32_t{rgb[0]} << 16) | (std::uint32_t{rgb[1]} << 8) | rgb[2]);
  return assemble(header, scanlines, options.level, &palette);
}

std::string encode_direct(const cv::Mat& image, const EncodeOptions& options) {
  const int channels = image.channels();
  const bool wide = image.depth() == CV_16U;
  Header header{image.cols, image.rows, wide ? 16 : 8,
                channels == 1   ? kColourGray
                : channels == 3 ? kColourRgb
                                : kColourRgba};
  const std::size_t bpp = static_cast<std::size_t>(channels) * (wide ? 2 : 1);
  const std::size_t n = static_cast<std::size_t>(image.cols) * bpp;
  std::vector<std::uint8_t> big_endian(wide ? static_cast<std::size_t>(image.rows) * n : 0);
  if (wide) {  // PNG samples are big-endian
    for (int r = 0; r < image.rows; ++r) {
      const std::uint16_t* src = image.ptr<std::uint16_t>(r);
      std::uint8_t* dst = &big_endian[static_cast<std::size_t>(r) * n];
      for (std::size_t i = 0; i < n / 2; ++i) {
        dst[2 * i] = static_cast<std::uint8_t>(src[i] >> 8);
        dst[2 * i + 1] = static_cast<std::uint8_t>(src[i]);
      }
    }
  }
  const auto row_bytes = [&](int r) -> const std::uint8_t* {
    return wide ? &big_endian[static_cast<std::size_t>(r) * n] : image.ptr<std::uint8_t>(r);
  };
  return assemble(header, filtered_scanlines(image.rows, n, bpp, options.filter, row_bytes), options.level,
                  nullptr);
}

}  // namespace

int distinct_colours(const cv::Mat& image) {
  TBV_CHECK(palette_candidate(image), "png", "distinct_colours needs an 8-bit gray or RGB image (type {})",
            image.type());
  std::vector<bool> seen(std::size_t{1} << 24, false);
  int n = 0;
  for (int row = 0; row < image.rows; ++row) {
    const std::uint8_t* px = image.ptr<std::uint8_t>(row);
    for (int col = 0; col < image.cols; ++col, px += image.channels()) {
      const std::uint32_t key = key_at(px, image.channels());
      if (!seen[key]) {
        seen[key] = true;
        ++n;
      }
    }
  }
  return n;
}

std::optional<Indexed> to_palette(const cv::Mat& image) {
  TBV_CHECK(palette_candidate(image), "png", "to_palette needs an 8-bit gray or RGB image (type {})",
            image.type());
  Indexed out;
  out.indices.create(image.rows, image.cols, CV_8UC1);
  ColourTable table;
  const bool fits = image.channels() == 1 ? index_pixels<1>(image, table, out.indices)
                                          : index_pixels<3>(image, table, out.indices);
  if (!fits) return std::nullopt;
  for (const std::uint32_t key : table.colours()) {
    if (image.channels() == 1)
      out.palette.push_back(
          {static_cast<std::uint8_t>(key), static_cast<std::uint8_t>(key), static_cast<std::uint8_t>(key)});
    else
      out.palette.push_back({static_cast<std::uint8_t>(key >> 16), static_cast<std::uint8_t>(key >> 8),
                             static_cast<std::uint8_t>(key)});
  }
  return out;
}

std::string encode(const cv::Mat& image, const EncodeOptions& options) {
  TBV_CHECK(!image.empty() && (image.depth() == CV_8U || image.depth() == CV_16U) &&
                (image.channels() == 1 || image.channels() == 3 || image.channels() == 4),
            "png encode", "need a non-empty 8/16-bit gray, RGB or RGBA image (type {})", image.type());
  TBV_CHECK(options.level >= 0 && options.level <= 12, "png encode", "level {} is not in 0..12",
            options.level);
  if (options.palette && palette_candidate(image)) {
    // Gray pays off only below 8 bits per pixel (an 8-bit palette is no smaller than 8-bit gray).
    const std::size_t max_colours = image.channels() == 1 ? 16 : 256;
    if (const auto indexed = to_palette(image); indexed && indexed->palette.size() <= max_colours)
      return encode_palette(*indexed, options);
  }
  return encode_direct(image, options);
}

}  // namespace tbv::png
