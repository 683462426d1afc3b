#pragma once
// PNG files as tbvgen writes them: our own encoder (PNG is signature + IHDR [+ PLTE] + IDAT + IEND,
// each chunk CRC-32'd) on libdeflate, which deflates the BEV rasters several times faster than
// OpenCV's zlib at the same size (measured: docs/performance.md, "PNG encoding").
//
// An 8-bit RGB image with at most 256 distinct colours, or an 8-bit gray one with at most 16, is
// stored as a palette PNG with 1-, 2-, 4- or 8-bit indices: the same pixels in a third (RGB) or
// less of the raw bytes (gray with more values stays 8-bit gray, which is no larger). The
// validity mask (3 values) becomes a 2-bit palette image, a map raster (a few flat colours and
// their anti-aliased blends) an 8-bit one when its blends stay within 256 colours. Readers get
// the colours back by expanding the palette: PIL `Image.open(f).convert("RGB")` (or "L" for the
// mask), cv2.imread gives BGR as for any colour PNG; image::decode_png returns RGB and
// image::decode_gray_png the gray values.
#include <opencv2/core.hpp>

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace tbv::png {

/// PNG scanline filters (the filter byte of each row), plus the usual per-row heuristic.
enum class Filter : std::uint8_t {
  None = 0,
  Sub = 1,
  Up = 2,
  Average = 3,
  Paeth = 4,
  Adaptive = 5  // per row, the filter whose output has the smallest sum of |signed byte|
};

/// The deflate level for flat-colour rasters (the BEV maps): on them libdeflate's levels 2-6 cost
/// the same CPU (level 1's match finder is slower on long runs) and 6 is 10-15 % smaller
/// (docs/stages/rasterize.md, "PNG files").
inline constexpr int kFlatRasterLevel = 6;

struct EncodeOptions {
  int level = 1;                         // libdeflate level 0 (stored) .. 12 (slowest, smallest)
  bool palette = true;                   // 8-bit RGB with <= 256 colours, gray with <= 16 -> palette PNG
  Filter filter = Filter::None;          // gray / RGB / RGBA layouts (None: smallest on the map rasters)
  Filter palette_filter = Filter::None;  // for palette layouts (indices are not magnitudes)
};

/// A lossless PNG of an 8- or 16-bit gray, RGB or RGBA image (rows top to bottom, RGB order).
/// Deterministic: the same pixels and options give the same bytes.
std::string encode(const cv::Mat& image, const EncodeOptions& options = {});

/// Encodes images that differ from one base image in some rows (the BEV map negatives differ
/// from the positive only in the rows their change reaches), deflating only what differs.
///
/// The rows are deflated in bands of kBandRows, each band on its own as a segment of one zlib
/// stream (deflate_segments.h). encode(image) compares each band's rows with the base's and
/// reuses the base's compressed band where they are equal, so it costs the changed bands plus a
/// comparison. The file is a standard PNG with the same pixels as encode(image, options) gives;
/// deflating in bands makes it ~0.4 % larger on the BEV maps (docs/stages/perturb.md).
///  * Layout: the base's. With a palette, the base's colours keep their indices and an image's
///    new colours follow; an image whose colours no longer fit the base's index depth gets a
///    plain encode().
///  * Deterministic: the bytes depend only on the base, the image and the options, not on
///    which images were encoded before (the base's bands are deflated when first reused).
///  * The encoder refers to the base's pixels (no copy): they must not change while it is used.
///  * Not thread-safe: one thread at a time per encoder.
class BandedEncoder {
 public:
  static constexpr int kBandRows = 128;  // 2001 rows: 16 bands; +0.4 % bytes, 64 rows cost +1 %

  BandedEncoder(const cv::Mat& base, const EncodeOptions& options);
  ~BandedEncoder();
  BandedEncoder(const BandedEncoder&) = delete;
  BandedEncoder& operator=(const BandedEncoder&) = delete;

  /// The PNG of `image`, which has the base's size and type. `reused_bands`, when given, is
  /// set to the number of bands whose compressed bytes came from the base (of band_count()).
  std::string encode(const cv::Mat& image, int* reused_bands = nullptr) const;
  int band_count() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

/// An image as palette indices: the distinct colours in order of first appearance (row-major),
/// and each pixel's index (CV_8UC1).
struct Indexed {
  std::vector<std::array<std::uint8_t, 3>> palette;
  cv::Mat indices;
};
/// The palette form of an 8-bit gray or RGB image; nullopt when it has more than 256 colours.
std::optional<Indexed> to_palette(const cv::Mat& image);

/// The number of distinct colours of an 8-bit gray or RGB image.
int distinct_colours(const cv::Mat& image);

}  // namespace tbv::png
