#include "formats/image_io.h"

#include <opencv2/imgproc.hpp>
#include <spng.h>
#include <turbojpeg.h>

#include <algorithm>
#include <cctype>
#include <memory>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "formats/png_writer.h"

namespace tbv::image {
namespace {

// Larger images are refused before any allocation: a corrupt header must not make us reserve
// gigabytes. 2^28 pixels is 16x a 4K frame, far above anything the pipeline handles.
constexpr long long kMaxPixels = 1LL << 28;
constexpr std::uint32_t kMaxPngSide = 1u << 16;

struct TjHandleCloser {
  void operator()(void* handle) const { tjDestroy(handle); }
};
using TjHandle = std::unique_ptr<void, TjHandleCloser>;

// One decompressor / compressor per thread: creating them costs far more than a header parse.
tjhandle decompressor() {
  thread_local TjHandle handle(tjInitDecompress());
  if (!handle) fail("libturbojpeg", "tjInitDecompress failed");
  return handle.get();
}

tjhandle compressor() {
  thread_local TjHandle handle(tjInitCompress());
  if (!handle) fail("libturbojpeg", "tjInitCompress failed");
  return handle.get();
}

struct JpegHeader {
  int width = 0;
  int height = 0;
};

JpegHeader parse_jpeg_header(std::string_view bytes, const std::string& where) {
  TBV_CHECK(bytes.size() >= 4, where, "not a JPEG ({} bytes)", bytes.size());
  const auto* data = reinterpret_cast<const unsigned char*>(bytes.data());
  TBV_CHECK(data[0] == 0xFF && data[1] == 0xD8, where, "not a JPEG (no SOI marker)");
  JpegHeader header;
  int subsampling = 0;
  int colorspace = 0;
  if (tjDecompressHeader3(decompressor(), data, static_cast<unsigned long>(bytes.size()), &header.width,
                          &header.height, &subsampling, &colorspace) != 0) {
    fail(where, "corrupt JPEG header: {}", tjGetErrorStr2(decompressor()));
  }
  TBV_CHECK(header.width > 0 && header.height > 0 &&
                static_cast<long long>(header.width) * header.height <= kMaxPixels,
            where, "implausible JPEG size {}x{}", header.width, header.height);
  return header;
}

tjscalingfactor scaling_factor(int scale_denominator, const std::string& where) {
  TBV_CHECK(
      scale_denominator == 1 || scale_denominator == 2 || scale_denominator == 4 || scale_denominator == 8,
      where, "JPEG scale denominator must be 1, 2, 4 or 8 (got {})", scale_denominator);
  int count = 0;
  const tjscalingfactor* factors = tjGetScalingFactors(&count);
  for (int i = 0; factors != nullptr && i < count; ++i) {
    if (factors[i].num == 1 && factors[i].denom == scale_denominator) return factors[i];
  }
  fail(where, "libturbojpeg does not offer scaling 1/{}", scale_denominator);
}

std::string lower_extension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

}  // namespace

cv::Size jpeg_size(std::string_view bytes, const std::string& where) {
  const JpegHeader header = parse_jpeg_header(bytes, where);
  return {header.width, header.height};
}

cv::Mat decode_jpeg(std::string_view bytes, const std::string& where, int scale_denominator) {
  const tjscalingfactor factor = scaling_factor(scale_denominator, where);
  const JpegHeader header = parse_jpeg_header(bytes, where);
  const int width = TJSCALED(header.width, factor);
  const int height = TJSCALED(header.height, factor);
  cv::Mat rgb(height, width, CV_8UC3);
  // Warnings (a truncated scan, bad Huffman data) are treated as corrupt data, not ignored:
  // a half-grey image must not flow silently into the orthoimage.
  const int status = tjDecompress2(decompressor(), reinterpret_cast<const unsigned char*>(bytes.data()),
                                   static_cast<unsigned long>(bytes.size()), rgb.data, width,
                                   static_cast<int>(rgb.step[0]), height, TJPF_RGB, TJFLAG_STOPONWARNING);
  if (status != 0) fail(where, "corrupt JPEG data: {}", tjGetErrorStr2(decompressor()));
  return rgb;
}

cv::Mat read_jpeg(const std::filesystem::path& path, int scale_denominator) {
  return decode_jpeg(read_file(path), path.string(), scale_denominator);
}

std::string encode_jpeg(const cv::Mat& rgb, int quality) {
  TBV_CHECK(!rgb.empty() && rgb.depth() == CV_8U && (rgb.channels() == 3 || rgb.channels() == 1),
            "encode_jpeg", "need a non-empty 8-bit RGB or gray image (type {})", rgb.type());
  TBV_CHECK(quality >= 1 && quality <= 100, "encode_jpeg", "quality {} is not in 1..100", quality);
  const bool gray = rgb.channels() == 1;
  const cv::Mat contiguous = rgb.isContinuous() ? rgb : rgb.clone();
  unsigned char* out = nullptr;
  unsigned long out_size = 0;
  const int status = tjCompress2(
      compressor(), contiguous.data, contiguous.cols, static_cast<int>(contiguous.step[0]), contiguous.rows,
      gray ? TJPF_GRAY : TJPF_RGB, &out, &out_size, gray ? TJSAMP_GRAY : TJSAMP_420, quality, 0);
  std::unique_ptr<unsigned char, void (*)(unsigned char*)> owned(out, tjFree);
  if (status != 0) fail("encode_jpeg", "tjCompress2 failed: {}", tjGetErrorStr2(compressor()));
  return std::string(reinterpret_cast<const char*>(out), out_size);
}

std::string encode_png(const cv::Mat& image, int compression) {
  TBV_CHECK(compression >= 0 && compression <= 12, "encode_png", "compression {} is not in 0..12",
            compression);
  png::EncodeOptions options;
  options.level = compression;
  return png::encode(image, options);
}

cv::Mat decode_png(std::string_view bytes, const std::string& where) {
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  TBV_CHECK(bytes.size() >= 8 &&
                std::equal(kSignature, kSignature + 8, reinterpret_cast<const unsigned char*>(bytes.data())),
            where, "not a PNG (bad signature)");
  // libspng, not OpenCV's imgcodecs: the same pixels, and a program that reads PNGs then does
  // not load imgcodecs' ~130 shared libraries (GDAL and its dependencies), which cost every
  // stage process ~70 ms of start-up.
  const std::unique_ptr<spng_ctx, void (*)(spng_ctx*)> ctx(spng_ctx_new(0), spng_ctx_free);
  TBV_CHECK(ctx != nullptr, where, "cannot create a PNG decoder");
  spng_set_image_limits(ctx.get(), kMaxPngSide, kMaxPngSide);
  spng_set_png_buffer(ctx.get(), bytes.data(), bytes.size());
  const auto check = [&where](int status) {
    if (status != 0) fail(where, "corrupt PNG: {}", spng_strerror(status));
  };
  spng_ihdr ihdr{};
  check(spng_get_ihdr(ctx.get(), &ihdr));
  TBV_CHECK(static_cast<long long>(ihdr.width) * ihdr.height <= kMaxPixels, where,
            "PNG of {}x{} pixels is too large", ihdr.width, ihdr.height);
  spng_trns trns{};
  const bool has_trns = spng_get_trns(ctx.get(), &trns) == 0;
  // Gray stays gray, everything else becomes RGB(A): palette images (the maps) are expanded,
  // with alpha only when they carry transparency.
  const bool sixteen = ihdr.bit_depth == 16;
  int format = 0, type = 0;
  switch (ihdr.color_type) {
    case SPNG_COLOR_TYPE_GRAYSCALE:
      format = sixteen ? SPNG_FMT_PNG : SPNG_FMT_G8;
      type = sixteen ? CV_16UC1 : CV_8UC1;
      break;
    case SPNG_COLOR_TYPE_TRUECOLOR:
      format = sixteen ? SPNG_FMT_PNG : SPNG_FMT_RGB8;
      type = sixteen ? CV_16UC3 : CV_8UC3;
      break;
    case SPNG_COLOR_TYPE_INDEXED:
      format = has_trns ? SPNG_FMT_RGBA8 : SPNG_FMT_RGB8;
      type = has_trns ? CV_8UC4 : CV_8UC3;
      break;
    default:  // gray + alpha, RGBA
      format = sixteen ? SPNG_FMT_RGBA16 : SPNG_FMT_RGBA8;
      type = sixteen ? CV_16UC4 : CV_8UC4;
      break;
  }
  cv::Mat decoded(static_cast<int>(ihdr.height), static_cast<int>(ihdr.width), type);
  std::size_t size = 0;
  check(spng_decoded_image_size(ctx.get(), format, &size));
  TBV_CHECK(size == decoded.total() * decoded.elemSize(), where, "unexpected PNG layout");
  check(spng_decode_image(ctx.get(), decoded.data, size, format, 0));  // SPNG_FMT_PNG: host-endian
  return decoded;
}

cv::Mat decode_gray_png(std::string_view bytes, const std::string& where) {
  const cv::Mat decoded = decode_png(bytes, where);
  if (decoded.type() == CV_8UC1) return decoded;
  TBV_CHECK(decoded.type() == CV_8UC3, where, "not an 8-bit gray image (type {})", decoded.type());
  // A gray palette PNG comes back as RGB with three equal channels.
  std::vector<cv::Mat> channels;
  cv::split(decoded, channels);
  TBV_CHECK(
      cv::countNonZero(channels[0] != channels[1]) == 0 && cv::countNonZero(channels[0] != channels[2]) == 0,
      where, "not a gray image (its colours are not all gray)");
  return channels[0];
}

void write_jpeg(const std::filesystem::path& path, const cv::Mat& rgb, int quality) {
  write_file_atomic(path, encode_jpeg(rgb, quality));
}

void write_png(const std::filesystem::path& path, const cv::Mat& image, int compression) {
  write_file_atomic(path, encode_png(image, compression));
}

cv::Mat read_gray_png(const std::filesystem::path& path) {
  return decode_gray_png(read_file(path), path.string());
}

cv::Mat read_image(const std::filesystem::path& path) {
  const std::string ext = lower_extension(path);
  if (ext == ".png") return decode_png(read_file(path), path.string());
  if (ext == ".jpg" || ext == ".jpeg") return read_jpeg(path);
  fail(path.string(), "unsupported image extension '{}' (expected .png, .jpg or .jpeg)", ext);
}

cv::Mat blend_map_over_image(const cv::Mat& image, const cv::Mat& map) {
  cv::Mat blend, drawn;
  cv::addWeighted(image, 0.5, map, 0.5, 0.0, blend);
  cv::cvtColor(map, drawn, cv::COLOR_RGB2GRAY);
  image.copyTo(blend, drawn == 0);
  return blend;
}

}  // namespace tbv::image
