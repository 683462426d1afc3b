#include "formats/png_writer.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <string_view>
#include <utility>

#include "core/error.h"
#include "formats/deflate_segments.h"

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

// Writes the palette index of each of `cols` pixels at `px` to `out`, stopping (false) at the
// 257th colour. Flat runs hit the last-colour cache, so a map raster costs about one compare and
// one store per pixel; the channel count is a template argument so the inner loop has no branch
// on it.
template <int Channels>
bool index_row(const std::uint8_t* px, int cols, ColourTable& table, std::uint8_t* out) {
  std::uint32_t last_key = ColourTable::kEmpty;
  int last_index = -1;
  for (int col = 0; col < cols; ++col, px += Channels) {
    const std::uint32_t key = key_at(px, Channels);
    if (key != last_key) {
      last_index = table.index_of(key);
      if (last_index < 0) return false;
      last_key = key;
    }
    out[col] = static_cast<std::uint8_t>(last_index);
  }
  return true;
}

bool index_row(const cv::Mat& image, int row, ColourTable& table, std::uint8_t* out) {
  return image.channels() == 1 ? index_row<1>(image.ptr<std::uint8_t>(row), image.cols, table, out)
                               : index_row<3>(image.ptr<std::uint8_t>(row), image.cols, table, out);
}

// Every pixel's palette index into `indices` (CV_8UC1, the image's size); false at the 257th
// colour.
bool index_pixels(const cv::Mat& image, ColourTable& table, cv::Mat& indices) {
  for (int row = 0; row < image.rows; ++row)
    if (!index_row(image, row, table, indices.ptr<std::uint8_t>(row))) return false;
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

// ---- PNG rows ----------------------------------------------------------------------------------

struct Header {
  int width = 0;
  int height = 0;
  int bit_depth = 8;
  std::uint8_t colour_type = kColourGray;
};

/// An image as PNG rows before filtering, in the layout chosen for it: the header, the palette
/// (palette layouts) and one row of PNG bytes per image row (`bytes`, CV_8UC1).
struct ScanRows {
  Header header;
  std::size_t bpp = 1;  // bytes per pixel for the filters (at least 1)
  Filter filter = Filter::None;
  std::vector<std::uint32_t> palette;  // 0xRRGGBB per entry; empty unless a palette layout
  cv::Mat bytes;

  int rows() const { return bytes.rows; }
  std::size_t row_size() const { return static_cast<std::size_t>(bytes.cols); }
  const std::uint8_t* row(int r) const { return bytes.ptr<std::uint8_t>(r); }
};

int index_bit_depth(std::size_t colours) {
  if (colours <= 2) return 1;
  if (colours <= 4) return 2;
  if (colours <= 16) return 4;
  return 8;
}

std::size_t max_palette_colours(const cv::Mat& image) {
  return image.channels() == 1 ? 16 : 256;
}

/// Packs a row of `cols` indices at `depth` bits each into `dst` (`size` bytes), leftmost pixel
/// in the high bits (PNG byte order).
void pack_row(const std::uint8_t* indices, int cols, int depth, std::uint8_t* dst, std::size_t size) {
  if (depth == 8) {
    std::memcpy(dst, indices, static_cast<std::size_t>(cols));
    return;
  }
  std::fill(dst, dst + size, std::uint8_t{0});
  const int per_byte = 8 / depth, mask = (1 << depth) - 1;
  for (int col = 0; col < cols; ++col) {
    dst[col / per_byte] |=
        static_cast<std::uint8_t>((indices[col] & mask) << (8 - depth * (col % per_byte + 1)));
  }
}

/// The header and palette of the palette layout of `image` with the colours of `table`.
ScanRows palette_header(const cv::Mat& image, const ColourTable& table, Filter filter) {
  ScanRows out;
  out.header = {image.cols, image.rows, index_bit_depth(table.colours().size()), kColourPalette};
  out.filter = filter;
  for (const std::uint32_t key : table.colours())
    out.palette.push_back(image.channels() == 1 ? key * 0x010101u : key);
  return out;
}

/// The palette layout of an image indexed into `table` (which may already hold colours: they
/// keep their indices); nullopt when the image's colours do not fit the layout's limit (256
/// for RGB; 16 for gray, as an 8-bit palette is no smaller than 8-bit gray).
std::optional<ScanRows> palette_rows(const cv::Mat& image, ColourTable& table, Filter filter) {
  cv::Mat indices(image.rows, image.cols, CV_8UC1);
  if (!index_pixels(image, table, indices) || table.colours().size() > max_palette_colours(image))
    return std::nullopt;
  ScanRows out = palette_header(image, table, filter);
  if (out.header.bit_depth == 8) {
    out.bytes = indices;
    return out;
  }
  const int per_byte = 8 / out.header.bit_depth;
  out.bytes.create(image.rows, (image.cols + per_byte - 1) / per_byte, CV_8UC1);
  for (int r = 0; r < image.rows; ++r) {
    pack_row(indices.ptr<std::uint8_t>(r), image.cols, out.header.bit_depth, out.bytes.ptr<std::uint8_t>(r),
             out.row_size());
  }
  return out;
}

/// palette_rows of `image` with the layout of `base` (rows) from `base_image` (pixels) and
/// `table` its colours: only the rows whose pixels differ from the base image's are indexed
/// (an equal row has the base's indices, as the base's colours keep theirs), so new colours
/// still come in the order a full indexing finds them. nullopt when the colours outgrow the
/// base's index depth.
std::optional<ScanRows> palette_rows_like(const cv::Mat& image, const cv::Mat& base_image,
                                          const ScanRows& base, ColourTable& table) {
  cv::Mat bytes = base.bytes.clone();
  std::vector<std::uint8_t> indices(static_cast<std::size_t>(image.cols));
  const std::size_t pixel_bytes =
      static_cast<std::size_t>(image.cols) * static_cast<std::size_t>(image.channels());
  for (int r = 0; r < image.rows; ++r) {
    if (std::memcmp(image.ptr<std::uint8_t>(r), base_image.ptr<std::uint8_t>(r), pixel_bytes) == 0) continue;
    if (!index_row(image, r, table, indices.data())) return std::nullopt;
    pack_row(indices.data(), image.cols, base.header.bit_depth, bytes.ptr<std::uint8_t>(r), base.row_size());
  }
  if (table.colours().size() > max_palette_colours(image) ||
      index_bit_depth(table.colours().size()) != base.header.bit_depth)
    return std::nullopt;
  ScanRows out = palette_header(image, table, base.filter);
  out.bytes = bytes;
  return out;
}

/// The gray / RGB / RGBA layout: the image's own bytes when 8-bit, big-endian samples when 16.
ScanRows direct_rows(const cv::Mat& image, Filter filter) {
  const int channels = image.channels();
  const bool wide = image.depth() == CV_16U;
  ScanRows out;
  out.header = {image.cols, image.rows, wide ? 16 : 8,
                channels == 1   ? kColourGray
                : channels == 3 ? kColourRgb
                                : kColourRgba};
  out.bpp = static_cast<std::size_t>(channels) * (wide ? 2 : 1);
  out.filter = filter;
  if (!wide) {
    out.bytes = image.reshape(1);  // the same data, one byte per column
    return out;
  }
  out.bytes.create(image.rows, image.cols * channels * 2, CV_8UC1);
  for (int r = 0; r < image.rows; ++r) {
    const std::uint16_t* src = image.ptr<std::uint16_t>(r);
    std::uint8_t* dst = out.bytes.ptr<std::uint8_t>(r);
    const auto samples = static_cast<std::size_t>(image.cols) * static_cast<std::size_t>(channels);
    for (std::size_t i = 0; i < samples; ++i) {
      dst[2 * i] = static_cast<std::uint8_t>(src[i] >> 8);
      dst[2 * i + 1] = static_cast<std::uint8_t>(src[i]);
    }
  }
  return out;
}

/// The layout encode() uses: a palette when allowed and the colours fit, else direct.
ScanRows scan_rows(const cv::Mat& image, const EncodeOptions& options, ColourTable* table_out = nullptr) {
  if (options.palette && palette_candidate(image)) {
    ColourTable table;
    if (auto rows = palette_rows(image, table, options.palette_filter)) {
      if (table_out != nullptr) *table_out = table;
      return std::move(*rows);
    }
  }
  return direct_rows(image, options.filter);
}

/// Whether a filter reads the row above (so a row's filtered bytes depend on it too).
bool reads_previous_row(Filter filter) {
  return filter != Filter::None && filter != Filter::Sub;
}

/// The filtered image data (filter byte + row bytes per row) of rows [r0, r1).
std::vector<std::uint8_t> filtered_scanlines(const ScanRows& rows, int r0, int r1) {
  const std::size_t n = rows.row_size();
  std::vector<std::uint8_t> out(static_cast<std::size_t>(r1 - r0) * (n + 1));
  const std::vector<std::uint8_t> zero_row(n, 0);
  std::vector<std::uint8_t> trial(rows.filter == Filter::Adaptive ? n : 0);
  const std::uint8_t* prev = r0 > 0 ? rows.row(r0 - 1) : zero_row.data();
  for (int r = r0; r < r1; ++r) {
    const std::uint8_t* row = rows.row(r);
    std::uint8_t* dst = &out[static_cast<std::size_t>(r - r0) * (n + 1)];
    if (rows.filter != Filter::Adaptive) {
      dst[0] = static_cast<std::uint8_t>(rows.filter);
      filter_row(rows.filter, row, prev, n, rows.bpp, dst + 1);
    } else {
      std::size_t best = SIZE_MAX;
      for (const Filter f : {Filter::None, Filter::Sub, Filter::Up, Filter::Average, Filter::Paeth}) {
        filter_row(f, row, prev, n, rows.bpp, trial.data());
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

/// The PNG file of `rows`' header and palette with `zlib` (the zlib stream of its filtered
/// scanlines) as the one IDAT chunk.
std::string assemble(const ScanRows& rows, std::string_view zlib) {
  const Header& header = rows.header;
  std::string out("\x89PNG\r\n\x1a\n", 8);
  std::string ihdr;
  put_u32(ihdr, static_cast<std::uint32_t>(header.width));
  put_u32(ihdr, static_cast<std::uint32_t>(header.height));
  ihdr += static_cast<char>(header.bit_depth);
  ihdr += static_cast<char>(header.colour_type);
  ihdr.append(3, '\0');  // deflate, adaptive filtering (per-row filter byte), no interlace
  put_chunk(out, "IHDR", ihdr.data(), ihdr.size());
  if (header.colour_type == kColourPalette) {
    std::string plte;
    for (const std::uint32_t key : rows.palette) {
      plte += static_cast<char>(key >> 16);
      plte += static_cast<char>(key >> 8);
      plte += static_cast<char>(key);
    }
    put_chunk(out, "PLTE", plte.data(), plte.size());
  }
  put_chunk(out, "IDAT", zlib.data(), zlib.size());
  put_chunk(out, "IEND", nullptr, 0);
  return out;
}

std::string zlib_compress(const std::vector<std::uint8_t>& data, int level) {
  libdeflate_compressor* c = deflate::compressor(level);
  std::string out(libdeflate_zlib_compress_bound(c, data.size()), '\0');
  const std::size_t n = libdeflate_zlib_compress(c, data.data(), data.size(), out.data(), out.size());
  TBV_CHECK(n > 0, "png encode", "libdeflate_zlib_compress failed ({} bytes in)", data.size());
  out.resize(n);
  return out;
}

void check_encodable(const cv::Mat& image, const EncodeOptions& options) {
  TBV_CHECK(!image.empty() && (image.depth() == CV_8U || image.depth() == CV_16U) &&
                (image.channels() == 1 || image.channels() == 3 || image.channels() == 4),
            "png encode", "need a non-empty 8/16-bit gray, RGB or RGBA image (type {})", image.type());
  TBV_CHECK(options.level >= 0 && options.level <= 12, "png encode", "level {} is not in 0..12",
            options.level);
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
  const bool fits = index_pixels(image, table, out.indices);
  if (!fits) return std::nullopt;
  for (const std::uint32_t key : table.colours()) {
    if (image.channels() == 1) {
      out.palette.push_back(
          {static_cast<std::uint8_t>(key), static_cast<std::uint8_t>(key), static_cast<std::uint8_t>(key)});
    } else {
      out.palette.push_back({static_cast<std::uint8_t>(key >> 16), static_cast<std::uint8_t>(key >> 8),
                             static_cast<std::uint8_t>(key)});
    }
  }
  return out;
}

std::string encode(const cv::Mat& image, const EncodeOptions& options) {
  check_encodable(image, options);
  const ScanRows rows = scan_rows(image, options);
  return assemble(rows, zlib_compress(filtered_scanlines(rows, 0, rows.rows()), options.level));
}

// ---- BandedEncoder ----------------------------------------------------------------------------

struct BandedEncoder::State {
  EncodeOptions options;
  cv::Mat base_image;
  int type = 0;  // the base's OpenCV type: every image encoded must have it
  ScanRows base;
  std::optional<ColourTable> base_colours;  // set when the base has a palette layout
  struct Band {
    std::string segment;  // deflate_segments.h
    std::uint32_t adler = 1;
    std::size_t size = 0;  // filtered bytes
  };
  std::vector<std::optional<Band>> bands;  // the base's, deflated when first reused

  int band_count() const { return (base.rows() + kBandRows - 1) / kBandRows; }
  std::pair<int, int> band_rows(int b) const {
    return {b * kBandRows, std::min(base.rows(), (b + 1) * kBandRows)};
  }

  static Band deflate_band(const ScanRows& rows, int r0, int r1, int level) {
    const std::vector<std::uint8_t> scan = filtered_scanlines(rows, r0, r1);
    return {deflate::compress_segment(scan.data(), scan.size(), level),
            deflate::adler32(scan.data(), scan.size()), scan.size()};
  }
  /// Whether rows [r0, r1) have the same PNG bytes in `rows` as in the base (and the row above
  /// too when the filter reads it).
  bool same_as_base(const ScanRows& rows, int r0, int r1) const {
    if (reads_previous_row(base.filter)) r0 = std::max(0, r0 - 1);
    const std::size_t n = base.row_size();
    for (int r = r0; r < r1; ++r)
      if (std::memcmp(rows.row(r), base.row(r), n) != 0) return false;
    return true;
  }
};

BandedEncoder::BandedEncoder(const cv::Mat& base, const EncodeOptions& options)
    : state_(std::make_unique<State>()) {
  check_encodable(base, options);
  state_->options = options;
  state_->type = base.type();
  state_->base_image = base;
  ColourTable colours;
  state_->base = scan_rows(base, options, &colours);
  if (state_->base.header.colour_type == kColourPalette) state_->base_colours = colours;
  state_->bands.resize(static_cast<std::size_t>(state_->band_count()));
}

BandedEncoder::~BandedEncoder() = default;

int BandedEncoder::band_count() const {
  return state_->band_count();
}

std::string BandedEncoder::encode(const cv::Mat& image, int* reused_bands) const {
  State& s = *state_;
  if (reused_bands != nullptr) *reused_bands = 0;
  check_encodable(image, s.options);
  TBV_CHECK(image.rows == s.base.header.height && image.cols == s.base.header.width && image.type() == s.type,
            "png encode", "a {}x{} image of type {} for a banded encoder of {}x{} type {}", image.cols,
            image.rows, image.type(), s.base.header.width, s.base.header.height, s.type);
  std::optional<ScanRows> rows;
  if (s.base_colours) {
    // The base's colours keep their indices, new ones follow; when that no longer fits the
    // base's index depth, every band would change anyway: a plain encode.
    ColourTable colours = *s.base_colours;
    rows = palette_rows_like(image, s.base_image, s.base, colours);
    if (!rows) return png::encode(image, s.options);
  } else {
    rows = direct_rows(image, s.options.filter);
  }
  const int count = s.band_count();
  std::vector<State::Band> fresh;
  fresh.reserve(static_cast<std::size_t>(count));  // no reallocation: `segments` views into it
  std::vector<std::string_view> segments;
  std::uint32_t adler = 1;
  for (int b = 0; b < count; ++b) {
    const auto [r0, r1] = s.band_rows(b);
    const State::Band* band = nullptr;
    if (s.same_as_base(*rows, r0, r1)) {
      std::optional<State::Band>& cached = s.bands[static_cast<std::size_t>(b)];
      if (!cached) cached = State::deflate_band(s.base, r0, r1, s.options.level);
      band = &*cached;
      if (reused_bands != nullptr) ++*reused_bands;
    } else {
      band = &fresh.emplace_back(State::deflate_band(*rows, r0, r1, s.options.level));
    }
    segments.push_back(band->segment);
    adler = deflate::adler32_combine(adler, band->adler, band->size);
  }
  return assemble(*rows, deflate::zlib_stream(segments, adler));
}

}  // namespace tbv::png
