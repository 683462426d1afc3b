#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "core/error.h"
#include "formats/image_io.h"
#include "formats/png_writer.h"

namespace tbv {
namespace {

constexpr int kBand = png::BandedEncoder::kBandRows;

// A BEV-map-like RGB raster: flat areas, anti-aliased edges and a gradient, so well over 256
// colours (the direct RGB layout, as the real maps).
cv::Mat map_like(int rows, int cols) {
  cv::Mat image(rows, cols, CV_8UC3, cv::Scalar(0, 0, 0));
  cv::fillPoly(image,
               std::vector<std::vector<cv::Point>>{
                   {{40, 10}, {cols - 30, 60}, {cols - 90, rows - 20}, {20, rows - 70}}},
               cv::Scalar(100, 100, 100), cv::LINE_AA);
  for (int k = 0; k < 6; ++k)
    cv::line(image, {k * 90, 0}, {k * 90 + 200, rows - 1}, cv::Scalar(250, 210, 1), 3, cv::LINE_AA);
  for (int c = 0; c < cols; ++c) image.at<cv::Vec3b>(rows / 3, c) = cv::Vec3b(c % 256, (c / 3) % 256, 7);
  return image;
}

std::string idat_bytes(const std::string& png) {
  std::string out;
  for (std::size_t at = 8; at + 12 <= png.size();) {
    const std::size_t n = (std::size_t{static_cast<unsigned char>(png[at])} << 24) |
                          (std::size_t{static_cast<unsigned char>(png[at + 1])} << 16) |
                          (std::size_t{static_cast<unsigned char>(png[at + 2])} << 8) |
                          static_cast<unsigned char>(png[at + 3]);
    if (png.compare(at + 4, 4, "IDAT") == 0) out += png.substr(at + 8, n);
    at += 12 + n;
  }
  return out;
}

std::size_t common_prefix(const std::string& a, const std::string& b) {
  std::size_t n = 0;
  while (n < a.size() && n < b.size() && a[n] == b[n]) ++n;
  return n;
}

double max_difference(const cv::Mat& a, const cv::Mat& b) {
  return cv::norm(a, b, cv::NORM_INF);
}

TEST(BandedPng, VariantsDecodeToTheirOwnPixelsAndReuseTheBaseBands) {
  const cv::Mat base = map_like(5 * kBand + 17, 1201);
  const png::EncodeOptions options{.level = png::kFlatRasterLevel};
  const png::BandedEncoder encoder(base, options);

  cv::Mat late = base.clone();  // a change in the last band only
  cv::circle(late, {200, 5 * kBand + 8}, 6, cv::Scalar(255, 255, 255), -1, cv::LINE_AA);
  cv::Mat spread = base.clone();  // a change across bands 1 and 2
  cv::rectangle(spread, {50, kBand - 5}, {300, 2 * kBand + 3}, cv::Scalar(0, 0, 255), -1);

  ASSERT_EQ(encoder.band_count(), 6);
  int reused_base = -1, reused_late = -1, reused_spread = -1;
  const std::string base_png = encoder.encode(base, &reused_base),
                    late_png = encoder.encode(late, &reused_late),
                    spread_png = encoder.encode(spread, &reused_spread);
  EXPECT_EQ(reused_base, 6);
  EXPECT_EQ(reused_late, 5);
  EXPECT_EQ(reused_spread, 3);  // bands 0-2 changed
  EXPECT_EQ(max_difference(image::decode_png(base_png, "base"), base), 0.0);
  EXPECT_EQ(max_difference(image::decode_png(late_png, "late"), late), 0.0);
  EXPECT_EQ(max_difference(image::decode_png(spread_png, "spread"), spread), 0.0);
  // Stock readers take it as any PNG.
  const cv::Mat bgr = cv::imdecode(
      cv::Mat(1, static_cast<int>(spread_png.size()), CV_8UC1, const_cast<char*>(spread_png.data())),
      cv::IMREAD_UNCHANGED);
  EXPECT_EQ(bgr.at<cv::Vec3b>(kBand, 60), cv::Vec3b(255, 0, 0));

  // The first five bands' compressed bytes are the base's: the streams agree up to the last band.
  const std::string base_idat = idat_bytes(base_png);
  EXPECT_GT(common_prefix(base_idat, idat_bytes(late_png)), base_idat.size() * 3 / 5);
  // The bytes depend only on the image, not on what was encoded before or on the base.
  EXPECT_EQ(late_png, png::BandedEncoder(late, options).encode(late));
  EXPECT_EQ(spread_png, encoder.encode(spread));
  // Deflating in bands costs little against one stream.
  const std::size_t banded = base_idat.size(), whole = idat_bytes(png::encode(base, options)).size();
  EXPECT_LT(static_cast<double>(banded), 1.05 * static_cast<double>(whole)) << banded << " vs " << whole;
}

TEST(BandedPng, PaletteImagesKeepTheBaseIndicesOrFallBackToAPlainEncode) {
  cv::Mat base(3 * kBand, 90, CV_8UC3, cv::Scalar(0, 0, 0));
  const cv::Vec3b colours[5] = {{0, 0, 0}, {100, 100, 100}, {169, 169, 169}, {250, 210, 1}, {255, 0, 0}};
  for (int r = 0; r < base.rows; ++r)
    for (int c = 0; c < base.cols; ++c) base.at<cv::Vec3b>(r, c) = colours[(r / 9 + c / 7) % 5];
  const png::BandedEncoder encoder(base, {});

  cv::Mat one_more = base.clone();  // 6 colours: still 4-bit indices
  one_more(cv::Rect(10, 2 * kBand + 4, 20, 3)).setTo(cv::Scalar(1, 2, 3));
  cv::Mat many = base.clone();  // 25 colours: 8-bit indices, a plain encode
  for (int k = 0; k < 20; ++k) many.at<cv::Vec3b>(kBand + 1, k) = cv::Vec3b(k, 200, 9);

  int reused = -1;
  const std::string one_more_png = encoder.encode(one_more, &reused), many_png = encoder.encode(many);
  EXPECT_EQ(reused, 2);  // the new colour is in band 2 only
  EXPECT_EQ(max_difference(image::decode_png(one_more_png, "one more"), one_more), 0.0);
  EXPECT_EQ(max_difference(image::decode_png(many_png, "many"), many), 0.0);
  EXPECT_EQ(static_cast<unsigned char>(one_more_png.at(24)), 4);  // bit depth, palette colour type
  EXPECT_EQ(static_cast<unsigned char>(one_more_png.at(25)), 3);
  EXPECT_EQ(many_png, png::encode(many, {}));
  // Removing a colour keeps the base's palette (an unused entry): the same pixels.
  cv::Mat fewer = base.clone();
  fewer.setTo(cv::Scalar(0, 0, 0));
  EXPECT_EQ(max_difference(image::decode_png(encoder.encode(fewer), "fewer"), fewer), 0.0);

  // The 2-bit validity-mask layout with a row change at a band's last row.
  cv::Mat mask(2 * kBand + 3, 101, CV_8UC1, cv::Scalar(255));
  mask(cv::Rect(0, 0, 30, 2 * kBand)).setTo(cv::Scalar(0));
  mask.at<std::uint8_t>(0, 50) = 128;  // three values: 2-bit indices
  const png::BandedEncoder mask_encoder(mask, {});
  cv::Mat changed = mask.clone();
  changed(cv::Rect(40, kBand - 1, 50, 1)).setTo(cv::Scalar(128));
  EXPECT_EQ(max_difference(image::decode_gray_png(mask_encoder.encode(changed), "mask"), changed), 0.0);
}

TEST(BandedPng, FiltersThatReadTheRowAboveRedoTheNextBand) {
  // With Up / Paeth a band's first row is filtered against the previous band's last row: a
  // change in that row alone must re-deflate both bands.
  cv::Mat base(3 * kBand, 37, CV_16UC1);
  for (int r = 0; r < base.rows; ++r)
    for (int c = 0; c < base.cols; ++c)
      base.at<std::uint16_t>(r, c) = static_cast<std::uint16_t>(r * 301 + c * 7);
  cv::Mat changed = base.clone();
  changed.at<std::uint16_t>(kBand - 1, 5) = 60000;
  for (const png::Filter filter :
       {png::Filter::Up, png::Filter::Paeth, png::Filter::Adaptive, png::Filter::Sub}) {
    png::EncodeOptions options;
    options.filter = filter;
    const png::BandedEncoder encoder(base, options);
    encoder.encode(base);  // the base's bands, deflated and cached
    int reused = -1;
    const cv::Mat back = image::decode_png(encoder.encode(changed, &reused), "16-bit");
    EXPECT_EQ(reused, filter == png::Filter::Sub ? 2 : 1);
    ASSERT_EQ(back.type(), CV_16UC1);
    EXPECT_EQ(max_difference(back, changed), 0.0) << static_cast<int>(filter);
  }
}

TEST(BandedPng, AnImageOfAnotherSizeOrTypeIsAnError) {
  const cv::Mat base = map_like(kBand + 3, 50);
  const png::BandedEncoder encoder(base, {});
  EXPECT_THROW(encoder.encode(map_like(kBand + 4, 50)), Error);
  cv::Mat gray;
  cv::cvtColor(base, gray, cv::COLOR_RGB2GRAY);
  EXPECT_THROW(encoder.encode(gray), Error);
}

}  // namespace
}  // namespace tbv
