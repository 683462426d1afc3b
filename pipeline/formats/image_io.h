#pragma once
// Image files: JPEG through libjpeg-turbo directly (2x faster than cv::imdecode here), PNG
// written by our encoder on libdeflate (formats/png_writer.h) and read through OpenCV. Images are
// 8-bit RGB (or single-channel) cv::Mat, rows top to bottom. Writes are atomic (core/files.h).
#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace tbv::image {

/// Decodes a JPEG to RGB. scale_denominator 1, 2, 4 or 8 uses libjpeg-turbo's DCT scaling.
cv::Mat decode_jpeg(std::string_view bytes, const std::string& where, int scale_denominator = 1);
cv::Mat read_jpeg(const std::filesystem::path& path, int scale_denominator = 1);
/// Width and height from the JPEG header without decoding.
cv::Size jpeg_size(std::string_view bytes, const std::string& where);

/// Encodes RGB (or gray) as baseline JPEG, 4:2:0, at `quality` (1..100). Deterministic.
std::string encode_jpeg(const cv::Mat& rgb, int quality);
/// Lossless PNG of RGB, RGBA or gray (8 or 16 bit); compression 0 (stored), 1 (fast) .. 12
/// (libdeflate levels). 8-bit RGB with at most 256 colours (gray with at most 16) is stored as a
/// palette PNG (png_writer.h), which decode_png reads back as RGB and decode_gray_png as gray.
std::string encode_png(const cv::Mat& image, int compression = 1);
/// RGB / RGBA / gray as stored; a palette PNG gives RGB.
cv::Mat decode_png(std::string_view bytes, const std::string& where);
/// A CV_8UC1 image from a gray PNG or a palette PNG whose colours are all gray (the validity
/// mask); tbv::Error naming `where` for anything else.
cv::Mat decode_gray_png(std::string_view bytes, const std::string& where);
cv::Mat read_gray_png(const std::filesystem::path& path);

void write_jpeg(const std::filesystem::path& path, const cv::Mat& rgb, int quality);
void write_png(const std::filesystem::path& path, const cv::Mat& image, int compression = 1);
/// Reads PNG or JPEG by extension; RGB(A).
cv::Mat read_image(const std::filesystem::path& path);

/// A preview of a map drawn over a camera image (both RGB, same size): their 50 % blend, and the
/// image alone where the map draws nothing (black), so unmapped road stays readable.
cv::Mat blend_map_over_image(const cv::Mat& image, const cv::Mat& map);

}  // namespace tbv::image
